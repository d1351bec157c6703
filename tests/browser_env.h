// What the browser tests (tests/browser/, Node and npm's playwright-core driving
// Debian's Chromium) need from the C++ side: where the scripts are, and
// playwright-core installed there.
#pragma once

#include <filesystem>
#include <string>

#include "tests/process.h"

namespace tabula::testing {

inline std::string browser_dir() {
  return TABULA_SOURCE_DIR "/tests/browser";
}

// "" when playwright-core is there (scripts/test installs it; a plain ctest run
// installs it now, from the npm registry), else why it is not.
inline std::string ensure_playwright() {
  const std::string dir = browser_dir();
  if (std::filesystem::exists(dir + "/node_modules/playwright-core")) return "";
  const auto install =
      run_process("/usr/bin/env", {"npm", "ci", "--prefix", dir, "--no-audit", "--no-fund"});
  return install.exit_code == 0 ? "" : "cannot install playwright-core:\n" + install.err;
}

}  // namespace tabula::testing
