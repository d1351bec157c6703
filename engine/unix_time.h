// Wall-clock time as the database stores it: whole seconds since 1970 (UTC),
// and as people read it (ISO 8601), at the edges: the protocol, the commands.
#pragma once

#include <chrono>
#include <cstdint>
#include <ctime>
#include <string>

namespace tabula {

inline std::int64_t unix_seconds() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// "2026-12-16T10:00:00Z"; "" for 0 (not yet).
inline std::string iso_utc(std::int64_t seconds) {
  if (seconds <= 0) return "";
  const auto time = static_cast<std::time_t>(seconds);
  std::tm parts{};
  gmtime_r(&time, &parts);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &parts);
  return text;
}

}  // namespace tabula
