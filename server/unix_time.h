// Wall-clock time as the database stores it: whole seconds since 1970 (UTC).
#pragma once

#include <chrono>
#include <cstdint>

namespace tabula::server {

inline std::int64_t unix_seconds() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace tabula::server
