// The static file server never leaves the web root, whatever the target says.
#include "server/static_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/scratch_dir.h"

namespace tabula::server {
namespace {

namespace fs = std::filesystem;

class StaticFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(base_ / "root" / "js");
    std::ofstream(base_ / "root" / "index.html") << "<p>hi</p>";
    std::ofstream(base_ / "root" / "js" / "app.js") << "1";
    std::ofstream(base_ / "root" / ".secret") << "x";
    std::ofstream(base_ / "outside.txt") << "private";
    fs::create_symlink(base_ / "outside.txt", base_ / "root" / "link.txt");
    root_ = (base_ / "root").string();
  }
  tabula::testing::ScratchDir dir_{"tabula_static_files_"};
  fs::path base_ = dir_.file("");
  std::string root_;
};

TEST_F(StaticFiles, ServesFilesUnderTheRoot) {
  auto index = resolve_static_file(root_, "/");
  ASSERT_TRUE(index.ok()) << index.error();
  EXPECT_EQ(fs::path(*index).filename(), "index.html");
  auto app = resolve_static_file(root_, "/js/app.js?v=3");
  ASSERT_TRUE(app.ok()) << app.error();
  EXPECT_EQ(fs::path(*app).filename(), "app.js");
  EXPECT_TRUE(resolve_static_file(root_, "/js/").ok() == false);  // no js/index.html
  EXPECT_FALSE(resolve_static_file(root_, "/missing.html").ok());
}

TEST_F(StaticFiles, RefusesTraversalAndHiddenFiles) {
  for (const char* target :
       {"/../outside.txt", "/js/../../outside.txt", "/./index.html", "/.secret", "js/app.js",
        "/js//app.js", "/..%2foutside.txt", "/js\\..\\..\\outside.txt", "/link.txt"}) {
    auto file = resolve_static_file(root_, target);
    EXPECT_FALSE(file.ok()) << target << " resolved to " << (file.ok() ? *file : "");
  }
  EXPECT_FALSE(resolve_static_file(root_, std::string_view("/index.html\0x", 13)).ok());
}

TEST(MimeType, KnowsTheWebClientsTypes) {
  EXPECT_EQ(mime_type("a/index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(mime_type("app.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(mime_type("style.css"), "text/css; charset=utf-8");
  EXPECT_EQ(mime_type("board.svg"), "image/svg+xml");
  EXPECT_EQ(mime_type("data.json"), "application/json");
  EXPECT_EQ(mime_type("blob"), "application/octet-stream");
}

}  // namespace
}  // namespace tabula::server
