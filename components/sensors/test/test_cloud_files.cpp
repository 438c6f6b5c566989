// Recorded clouds: PCD and PLY round trips keep the organization and the NaN pixels; a
// directory plays in name order; every broken file is an error naming the file and what
// is wrong (and nothing hangs: ctest's timeout would catch it).
#include <palpate/sensors/cloud_files.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

using namespace palpate;
namespace fs = std::filesystem;

namespace {
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("palpate_clouds_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

std::vector<float> grid(uint32_t w, uint32_t h) {
  std::vector<float> xyz;
  for (uint32_t v = 0; v < h; ++v)
    for (uint32_t u = 0; u < w; ++u) {
      const bool hole = (u + v) % 7 == 0;
      xyz.push_back(hole ? NAN : 0.001f * u);
      xyz.push_back(hole ? NAN : 0.002f * v);
      xyz.push_back(hole ? NAN : 0.1f + 0.0001f * u * v);
    }
  return xyz;
}

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::string error_of(const std::string& path) {
  try {
    sensors::load_cloud_file(path);
  } catch (const sensors::CloudFileError& e) {
    return e.what();
  }
  return "";
}

// Reads x, y, z of point i (FLOAT32 layout check done by the loader).
Eigen::Vector3f point(const sensors::RecordedCloud& c, size_t i) {
  const perception::XyzLayout l = perception::check_layout(c.view());
  Eigen::Vector3f p;
  for (int k = 0; k < 3; ++k) std::memcpy(&p[k], c.data.data() + i * c.point_step + l.offset[k], 4);
  return p;
}
}  // namespace

TEST(CloudFiles, OrganizedRoundTripKeepsGridAndHoles) {
  TempDir d;
  const uint32_t w = 16, h = 9;
  const std::vector<float> xyz = grid(w, h);
  for (const std::string ext : {".pcd", ".ply"}) {
    const std::string f = d.file("cloud" + ext);
    sensors::save_cloud_file(f, xyz, w, h);
    const sensors::RecordedCloud c = sensors::load_cloud_file(f);
    ASSERT_EQ(c.width * c.height, w * h) << ext;
    if (ext == ".pcd") {  // PCD stores the organization; PCL's PLY writer keeps it as obj_info
      EXPECT_EQ(c.width, w);
      EXPECT_EQ(c.height, h);
    }
    for (size_t i = 0; i < w * h; ++i) {
      const Eigen::Vector3f p = point(c, i);
      if (std::isnan(xyz[3 * i])) {
        EXPECT_TRUE(std::isnan(p.x()) && std::isnan(p.z())) << ext << " point " << i;
      } else {
        EXPECT_FLOAT_EQ(p.x(), xyz[3 * i]) << ext;
        EXPECT_FLOAT_EQ(p.z(), xyz[3 * i + 2]) << ext;
      }
    }
  }
}

TEST(CloudFiles, AsciiDoubleCloudWithExtraFields) {
  TempDir d;
  const std::string f = d.file("scan.pcd");
  write(f,
        "# .PCD v0.7\nVERSION 0.7\nFIELDS intensity x y z\nSIZE 4 8 8 8\nTYPE F F F F\nCOUNT 1 1 1 1\n"
        "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
        "1 0.1 0.2 0.3\n2 0.4 0.5 0.6\n3 0.7 0.8 0.9\n");
  const sensors::RecordedCloud c = sensors::load_cloud_file(f);
  EXPECT_EQ(c.width, 3u);
  EXPECT_EQ(c.height, 1u);
  const perception::XyzLayout l = perception::check_layout(c.view());
  EXPECT_TRUE(l.f64);
  double y = 0;
  std::memcpy(&y, c.data.data() + 2 * c.point_step + l.offset[1], 8);
  EXPECT_DOUBLE_EQ(y, 0.8);
}

TEST(CloudFiles, DirectoryInNameOrder) {
  TempDir d;
  const std::vector<float> xyz = grid(4, 4);
  for (const char* n : {"b_0002.pcd", "a_0001.ply", "c_0003.pcd"}) sensors::save_cloud_file(d.file(n), xyz, 4, 4);
  write(d.file("notes.txt"), "not a cloud");
  const auto files = sensors::list_cloud_files(d.path.string());
  ASSERT_EQ(files.size(), 3u);
  EXPECT_NE(files[0].find("a_0001.ply"), std::string::npos);
  EXPECT_NE(files[2].find("c_0003.pcd"), std::string::npos);
  EXPECT_EQ(sensors::list_cloud_files(files[1]).size(), 1u);
  fs::create_directories(d.path / "empty");
  EXPECT_THROW(sensors::list_cloud_files((d.path / "empty").string()), sensors::CloudFileError);
  EXPECT_THROW(sensors::list_cloud_files(d.file("missing")), sensors::CloudFileError);
}

TEST(CloudFiles, BrokenFilesAreNamedErrors) {
  TempDir d;
  const std::vector<float> xyz = grid(8, 8);
  sensors::save_cloud_file(d.file("good.pcd"), xyz, 8, 8);
  std::ifstream in(d.file("good.pcd"), std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  EXPECT_NE(error_of(d.file("missing.pcd")).find("no such file"), std::string::npos);
  write(d.file("cloud.xyz"), "1 2 3\n");
  EXPECT_NE(error_of(d.file("cloud.xyz")).find("unknown extension '.xyz'"), std::string::npos);
  write(d.file("garbage.pcd"), "this is not a point cloud\n\x01\x02\x03");
  // (PCL 1.13 itself SIGSEGVs on these two: the loader checks the header first.)
  EXPECT_NE(error_of(d.file("garbage.pcd")).find("garbage.pcd: not a PCD file"), std::string::npos);
  write(d.file("truncated.pcd"), good.substr(0, good.size() - 100));
  EXPECT_NE(error_of(d.file("truncated.pcd")).find("truncated.pcd"), std::string::npos);
  write(d.file("empty.pcd"), "");
  EXPECT_NE(error_of(d.file("empty.pcd")).find("empty.pcd: not a PCD file"), std::string::npos);
  write(d.file("nofields.pcd"), "VERSION 0.7\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_NE(error_of(d.file("nofields.pcd")).find("lacks FIELDS"), std::string::npos);
  sensors::save_cloud_file(d.file("good.ply"), xyz, 8, 8);
  std::ifstream ply_in(d.file("good.ply"), std::ios::binary);
  const std::string ply((std::istreambuf_iterator<char>(ply_in)), std::istreambuf_iterator<char>());
  write(d.file("short.ply"), ply.substr(0, ply.size() - 200));
  EXPECT_NE(error_of(d.file("short.ply")).find("short.ply"), std::string::npos);
  write(d.file("noheader.ply"), "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n");
  EXPECT_NE(error_of(d.file("noheader.ply")).find("no end_header"), std::string::npos);
  write(d.file("magic.ply"), "PCL\nend_header\n");
  EXPECT_NE(error_of(d.file("magic.ply")).find("no 'ply' magic"), std::string::npos);
  write(d.file("nox.pcd"),
        "VERSION 0.7\nFIELDS intensity y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
        "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2 3\n");
  const std::string nox = error_of(d.file("nox.pcd"));
  EXPECT_NE(nox.find("nox.pcd"), std::string::npos);
  EXPECT_NE(nox.find("'x'"), std::string::npos) << nox;
  // Found by fuzz_cloud_file (the same inputs are fuzz/regressions/cloud_file/*_pcd): PCL 1.13
  // SIGSEGVs on a header whose first line is no PCD key, and allocates what COUNT declares
  // before it reads the body (the third took it past 2 GB from 195 bytes).
  write(d.file("nokey.pcd"), std::string("V\nFIELDS z\nSIZE \x01\x00\nTYPE F \nWIDTH 6\nDATA binary", 46));
  EXPECT_NE(error_of(d.file("nokey.pcd")).find("nokey.pcd: not a PCD file (header line 1 has no PCD key: 'V')"),
            std::string::npos);
  write(d.file("blank.pcd"), std::string("E\nFIELDS  \nSIZE \xff\nTYPE \x12\nWIDTH \x00" "4\nDATA binary", 45));
  EXPECT_NE(error_of(d.file("blank.pcd")).find("blank.pcd: not a PCD file"), std::string::npos);
  write(d.file("count.pcd"),
        std::string("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 99999999999999999999999999991 1\nWIDTH 2\n"
                    "HEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n0 0 0.3\n0.01 0 0N3\n0 0.01 0.3\nna- na\x8b\xdfn"
                    "\x01\x00\x00\x00" "Fan\n", 195));
  EXPECT_NE(error_of(d.file("count.pcd")).find("count.pcd: PCD COUNT '99999999999999999999999999991' is not a count"),
            std::string::npos);
  write(d.file("large.pcd"),
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 4000000000 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\n"
        "DATA ascii\n0 0 0.3\n0.01 0 0.3\n");
  EXPECT_NE(error_of(d.file("large.pcd")).find("large.pcd: PCD header declares 2 x 2 points of 16000000008 bytes"),
            std::string::npos);
  write(d.file("fields.pcd"), "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n");
  EXPECT_NE(error_of(d.file("fields.pcd")).find("PCD SIZE has 2 entries for 3 FIELDS"), std::string::npos);
  EXPECT_THROW(sensors::save_cloud_file(d.file("bad.pcd"), xyz, 9, 8), sensors::CloudFileError);
  EXPECT_THROW(sensors::save_cloud_file(d.file("bad.obj"), xyz, 8, 8), sensors::CloudFileError);
}
