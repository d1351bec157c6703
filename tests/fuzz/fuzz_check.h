// What the fuzz targets share: a check that aborts with a message (libFuzzer
// then saves the input as a crash), and a scratch file for inputs that are files.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace tabula::fuzz {

// Aborts when `ok` is false: a broken invariant is a crash the fuzzer keeps.
inline void check(bool ok, std::string_view what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz check failed: %.*s\n", static_cast<int>(what.size()), what.data());
    std::abort();
  }
}

// `bytes` written to a file of this process's own (one path per process, reused
// by every input), for the readers that take a path.
inline std::string scratch_file(std::string_view bytes, const char* suffix) {
  // In memory where there is /dev/shm: SQLite's syncs cost nothing there.
  const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  const std::string path = std::string(dir) + "/tabula-fuzz-" + std::to_string(getpid()) + suffix;
  std::FILE* file = std::fopen(path.c_str(), "wb");
  check(file != nullptr, "cannot write the scratch file");
  std::fwrite(bytes.data(), 1, bytes.size(), file);
  std::fclose(file);
  return path;
}

}  // namespace tabula::fuzz
