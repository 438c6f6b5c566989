// URL → file mapping: what may be served and what must be refused.
#include "palpate/view/http_files.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace palpate::view {
namespace {

namespace fs = std::filesystem;

class HttpFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/palpate_view_http_XXXXXX";
    ASSERT_NE(::mkdtemp(pattern), nullptr);
    root_ = fs::canonical(pattern);
    fs::create_directories(root_ / "page" / "js");
    fs::create_directories(root_ / "outside");
    write(root_ / "page" / "index.html");
    write(root_ / "page" / "js" / "app.js");
    write(root_ / "page" / "js" / "index.html");
    write(root_ / "outside" / "secret.txt");
    fs::create_symlink(root_ / "outside" / "secret.txt", root_ / "page" / "escape.txt");
    fs::create_symlink(root_ / "page" / "js" / "app.js", root_ / "page" / "alias.js");
    mounts_ = {{"/", (root_ / "page").string()}, {"/three", PALPATE_VIEW_THREE_DIR}};
  }
  void TearDown() override { fs::remove_all(root_); }
  static void write(const fs::path& path) { std::ofstream(path) << "x"; }
  std::string page(const std::string& relative) const { return (root_ / "page" / relative).string(); }

  fs::path root_;
  std::vector<HttpMount> mounts_;
};

TEST_F(HttpFiles, ServesFilesAndIndexes) {
  EXPECT_EQ(resolve_http_file(mounts_, "/"), page("index.html"));
  EXPECT_EQ(resolve_http_file(mounts_, "/index.html?v=3#top"), page("index.html"));
  EXPECT_EQ(resolve_http_file(mounts_, "/js/app.js"), page("js/app.js"));
  EXPECT_EQ(resolve_http_file(mounts_, "/js/"), page("js/index.html"));
  EXPECT_EQ(resolve_http_file(mounts_, "/js/%61pp.js"), page("js/app.js"));
  EXPECT_EQ(resolve_http_file(mounts_, "/alias.js"), page("js/app.js"));  // a link inside the mount
}

TEST_F(HttpFiles, RefusesEscapesAndOddPaths) {
  for (const char* url : {"/../outside/secret.txt", "/js/../index.html", "/%2e%2e/outside/secret.txt",
                          "/%2E%2E%2Foutside%2Fsecret.txt", "/./index.html", "//index.html", "/js//app.js",
                          "/js\\app.js", "/index.html%00.js", "/%zz", "/%2", "", "index.html",
                          "/escape.txt", "/js", "/missing.html", "/three/../../etc/passwd",
                          "/../etc/passwd", "/three/build/../../../../etc/passwd", "/etc/passwd"}) {
    EXPECT_EQ(resolve_http_file(mounts_, url), std::nullopt) << url;
  }
}

TEST_F(HttpFiles, LongestPrefixWinsSegmentWise) {
  // Debian's libjs-three: build/three.min.js links to ../three.min.js, inside the mount.
  EXPECT_EQ(resolve_http_file(mounts_, "/three/build/three.min.js"),
            fs::canonical(PALPATE_VIEW_THREE_DIR "/three.min.js").string());
  EXPECT_EQ(resolve_http_file(mounts_, "/three/examples/js/controls/OrbitControls.js"),
            std::string(PALPATE_VIEW_THREE_DIR "/examples/js/controls/OrbitControls.js"));
  // "/threex" is not under "/three": it falls to "/", where no such file exists.
  write(root_ / "page" / "threex");
  EXPECT_EQ(resolve_http_file(mounts_, "/threex"), page("threex"));
  // No fallback: /three/index.html is looked up in the three mount only.
  EXPECT_EQ(resolve_http_file(mounts_, "/three/"), std::nullopt);
}

TEST_F(HttpFiles, TrailingSlashInAPrefixIsIgnoredAndRelativePrefixesNeverMatch) {
  const std::vector<HttpMount> slashed = {{"/js/", (root_ / "page" / "js").string()}};
  EXPECT_EQ(resolve_http_file(slashed, "/js/app.js"), page("js/app.js"));
  const std::vector<HttpMount> relative = {{"js", (root_ / "page" / "js").string()}};
  EXPECT_EQ(resolve_http_file(relative, "/js/app.js"), std::nullopt);
}

TEST_F(HttpFiles, MissingMountDirectoryServesNothing) {
  const std::vector<HttpMount> mounts = {{"/", (root_ / "nowhere").string()}};
  EXPECT_EQ(resolve_http_file(mounts, "/"), std::nullopt);
  EXPECT_EQ(resolve_http_file({}, "/"), std::nullopt);
}

TEST(ContentType, ByExtension) {
  EXPECT_EQ(content_type_for("/a/index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(content_type_for("three.min.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_for("style.css"), "text/css; charset=utf-8");
  EXPECT_EQ(content_type_for("logo.png"), "image/png");
  EXPECT_EQ(content_type_for("scene.json"), "application/json");
  EXPECT_EQ(content_type_for("mesh.stl"), "application/octet-stream");
  EXPECT_EQ(content_type_for("js"), "application/octet-stream");
}

}  // namespace
}  // namespace palpate::view
