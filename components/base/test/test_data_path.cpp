#include <palpate/base/data_path.hpp>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

using palpate::data_dir;
using palpate::resolve_data_path;

namespace {
bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
}  // namespace

TEST(DataPath, DataDirHoldsTheConfig) {
  // Found beside the library (the build tree mirrors the install), not from a compiled-in path.
  EXPECT_TRUE(exists(data_dir() + "/config/qos.yaml")) << data_dir();
  EXPECT_TRUE(exists(data_dir() + "/scene_meshes")) << data_dir();
  EXPECT_NE(data_dir().find("share/palpate"), std::string::npos) << data_dir();
}

TEST(DataPath, AbsoluteStays) { EXPECT_EQ(resolve_data_path("/etc/hostname"), "/etc/hostname"); }

TEST(DataPath, RelativeResolvesAgainstWorkingDirectoryFirst) {
  char dir_template[] = "/tmp/palpate_data_path_XXXXXX";
  ASSERT_NE(::mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  char old[4096];
  ASSERT_NE(::getcwd(old, sizeof old), nullptr);
  ASSERT_EQ(::chdir(dir.c_str()), 0);
  ::mkdir("config", 0755);
  std::ofstream("config/qos.yaml") << "x";
  // Exists in the working directory: the user's file wins over the installed one.
  EXPECT_EQ(resolve_data_path("config/qos.yaml"), "config/qos.yaml");
  // Not in the working directory: the installed data.
  EXPECT_EQ(resolve_data_path("config/mtm.urdf"), data_dir() + "/config/mtm.urdf");
  EXPECT_TRUE(exists(resolve_data_path("config/mtm.urdf")));
  ASSERT_EQ(::chdir(old), 0);
  std::remove((dir + "/config/qos.yaml").c_str());
  ::rmdir((dir + "/config").c_str());
  ::rmdir(dir.c_str());
}
