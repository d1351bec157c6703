// The Debian package (issue 23), built by cpack from this build as
// scripts/package does. Ground truth from outside the build: the libraries the
// binary needs (readelf) and the Debian packages that hold them (dpkg -S) must
// all be in its Depends; the files a user runs and reads are in it; its
// maintainer script makes the service's user; systemd-analyze accepts the unit.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "tests/process.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

namespace fs = std::filesystem;
using testing::run_process;

std::string read_file(const fs::path& path) {
  std::ifstream file(path);
  return {std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
}

std::string trimmed(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

// The Debian packages of the shared libraries `binary` links: its NEEDED
// entries (readelf), where the loader finds them here (ldd), and the package
// that installed each file (dpkg -S; with /usr merged a file may be listed
// under /lib or /usr/lib).
std::set<std::string> packages_of_needed_libraries(const std::string& binary) {
  const auto dynamic = run_process("/usr/bin/readelf", {"-d", binary});
  EXPECT_EQ(dynamic.exit_code, 0) << dynamic.err;
  const auto loaded = run_process("/usr/bin/ldd", {binary});
  EXPECT_EQ(loaded.exit_code, 0) << loaded.err;
  std::set<std::string> packages;
  const std::regex needed(R"(\(NEEDED\)\s+Shared library: \[([^\]]+)\])");
  for (std::sregex_iterator it(dynamic.out.begin(), dynamic.out.end(), needed), end; it != end;
       ++it) {
    const std::string soname = (*it)[1];
    // "\tlibsqlite3.so.0 => /lib/x86_64-linux-gnu/libsqlite3.so.0 (0x...)"
    std::string line = "\t";
    line += soname;
    line += " => ";
    const auto at = loaded.out.find(line);
    if (at == std::string::npos) {
      ADD_FAILURE() << soname << " not in: " << loaded.out;
      continue;
    }
    const auto start = at + line.size();
    const fs::path path = loaded.out.substr(start, loaded.out.find(' ', start) - start);
    std::string owner;
    for (const fs::path& candidate :
         {path, fs::weakly_canonical(path), fs::path("/usr") / path.relative_path()}) {
      const auto searched = run_process("/usr/bin/dpkg", {"-S", candidate.string()});
      if (searched.exit_code == 0) {
        owner = searched.out.substr(0, searched.out.find_first_of(":,"));
        break;
      }
    }
    EXPECT_FALSE(owner.empty()) << "no package holds " << path;
    if (!owner.empty()) packages.insert(owner);
  }
  return packages;
}

TEST(Package, TheDebianPackageHasItsFilesDependenciesUserAndAValidUnit) {
  testing::ScratchDir dir("tabula-package-");
  const auto built = run_process(
      CPACK_COMMAND,
      {"-G", "DEB", "--config", TABULA_BUILD_DIR "/CPackConfig.cmake", "-B", dir.file("out")});
  ASSERT_EQ(built.exit_code, 0) << built.out << built.err;
  const std::string version = trimmed(run_process(testing::tabula_binary(), {"--version"}).out);
  const std::string deb = dir.file("out/tabula_" + version + "_amd64.deb");
  ASSERT_TRUE(fs::exists(deb)) << "no " << deb << " in: " << built.out;

  const auto field = [&](const std::string& name) {
    return trimmed(run_process("/usr/bin/dpkg-deb", {"--field", deb, name}).out);
  };
  EXPECT_EQ(field("Package"), "tabula");
  EXPECT_EQ(field("Version"), version);
  EXPECT_EQ(field("Architecture"), "amd64");
  const std::string depends = field("Depends");
  std::set<std::string> wanted = packages_of_needed_libraries(testing::tabula_binary());
  EXPECT_TRUE(wanted.count("libsqlite3-0")) << "readelf found no SQLite";
  wanted.insert("adduser");        // the maintainer script's
  std::set<std::string> declared;  // "libc6 (>= 2.34), adduser" -> {libc6, adduser}
  std::istringstream entries(depends);
  for (std::string entry; std::getline(entries, entry, ',');) {
    std::istringstream words(entry);
    std::string name;
    words >> name;
    declared.insert(name);
  }
  for (const std::string& package : wanted) {
    EXPECT_TRUE(declared.count(package)) << package << " is not in Depends: " << depends;
  }

  const auto listing = run_process("/usr/bin/dpkg-deb", {"--contents", deb});
  for (const char* file :
       {"./usr/bin/tabula", "./usr/share/tabula/web/index.html",
        "./usr/share/tabula/checkers-ntuple.weights", "./usr/share/tabula/checkers-ntuple.json",
        "./usr/share/tabula/three-move-openings.txt", "./usr/share/doc/tabula/README.md",
        "./usr/lib/systemd/system/tabula.service"}) {
    EXPECT_NE(listing.out.find(std::string(" ") + file + "\n"), std::string::npos) << file;
  }

  const std::string root = dir.file("root"), control = dir.file("control");
  ASSERT_EQ(run_process("/usr/bin/dpkg-deb", {"--extract", deb, root}).exit_code, 0);
  ASSERT_EQ(run_process("/usr/bin/dpkg-deb", {"--control", deb, control}).exit_code, 0);
  EXPECT_NE(read_file(control + "/postinst").find("adduser --system"), std::string::npos);
  EXPECT_NE(fs::status(control + "/postinst").permissions() & fs::perms::owner_exec,
            fs::perms::none);

  // systemd-analyze checks that ExecStart's program exists: point it at the
  // unpacked one, the rest of the unit as shipped.
  std::string unit = read_file(root + "/usr/lib/systemd/system/tabula.service");
  EXPECT_NE(unit.find("User=tabula"), std::string::npos);
  EXPECT_NE(unit.find("Restart=on-failure"), std::string::npos);
  EXPECT_NE(unit.find("NoNewPrivileges=yes"), std::string::npos);
  EXPECT_NE(unit.find("ProtectSystem="), std::string::npos);
  unit = std::regex_replace(unit, std::regex("/usr/bin/tabula"), root + "/usr/bin/tabula");
  std::ofstream(dir.file("tabula.service")) << unit;
  const auto verified =
      run_process("/usr/bin/systemd-analyze", {"verify", dir.file("tabula.service")});
  EXPECT_EQ(verified.exit_code, 0) << verified.out << verified.err;
  EXPECT_EQ(verified.err, "") << "systemd-analyze warns";
}

}  // namespace
}  // namespace tabula
