// Recorded clouds: PCD and PLY round trips keep the organization and the NaN pixels; a
// directory plays in name order; every broken file is an error naming the file and what
// is wrong (and nothing hangs: ctest's timeout would catch it).
#include <palpate/sensors/cloud_files.hpp>

#include "../src/pcd_reader.hpp"

#include <gtest/gtest.h>
#include <pcl/conversions.h>
#include <pcl/io/lzf.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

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
  // Found by fuzz_cloud_file (finding 13, fuzz/regressions/cloud_file/negative_vertex_count_ply):
  // PCL 1.13's PLYReader allocates what an element's count says before reading it (32 GB for -4).
  const std::string ply_head = "ply\nformat binary_little_endian 1.0\ncomment PCL generated\n";
  write(d.file("negative.ply"), ply_head + "element vertex -4\nproperty float x\nend_header\n");
  EXPECT_NE(error_of(d.file("negative.ply")).find("negative.ply: PLY header line 4: an element is 'element NAME COUNT'"),
            std::string::npos);
  write(d.file("many.ply"), ply_head + "element vertex 1000000\nproperty float x\nproperty list uchar int i\n"
                                       "end_header\n0123456789");
  EXPECT_NE(error_of(d.file("many.ply")).find("many.ply: PLY header declares elements of at least 5000000 bytes, more "
                                              "than its 10-byte body holds"),
            std::string::npos)
      << error_of(d.file("many.ply"));
  write(d.file("type.ply"), ply_head + "element vertex 1\nproperty float128 x\nend_header\n");
  EXPECT_NE(error_of(d.file("type.ply")).find("PLY header line 5: 'float128' is no PLY type"), std::string::npos);
  write(d.file("line.ply"), ply_head + "elements vertex 1\nend_header\n");
  EXPECT_NE(error_of(d.file("line.ply")).find("PLY header line 4: 'elements' is no PLY header line"), std::string::npos);
  write(d.file("empty_element.ply"), ply_head + "element vertex 99999999\nend_header\n");
  EXPECT_NE(error_of(d.file("empty_element.ply")).find("PLY element 'vertex' has 99999999 items and no property"),
            std::string::npos);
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

namespace {
// A cloud of every PointCloud2 datatype, a field with COUNT 3 and a gap PCL's writer fills with
// padding ("_"), as a PCLPointCloud2 (what PCL's own PCD writers take).
pcl::PCLPointCloud2 every_datatype_cloud(uint32_t width, uint32_t height) {
  pcl::PCLPointCloud2 c;
  c.width = width;
  c.height = height;
  uint32_t offset = 0;
  const auto add = [&](const std::string& name, uint8_t datatype, uint32_t size, uint32_t count, uint32_t gap = 0) {
    pcl::PCLPointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = datatype;
    f.count = count;
    c.fields.push_back(f);
    offset += size * count + gap;
  };
  using namespace perception;
  add("x", FLOAT32, 4, 1);
  add("y", FLOAT32, 4, 1);
  add("z", FLOAT32, 4, 1, 4);  // 4 bytes of padding after z, as pcl::PointXYZ has
  add("range", FLOAT64, 8, 1);
  add("ring", UINT16, 2, 1);
  add("label", INT8, 1, 1);
  add("flags", UINT8, 1, 1);
  add("normal", FLOAT32, 4, 3);
  add("t", INT32, 4, 1);
  add("id", UINT32, 4, 1);
  add("gain", INT16, 2, 1, 2);
  c.point_step = offset;
  c.row_step = offset * width;
  c.data.assign(static_cast<size_t>(c.row_step) * height, 0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-2, 2);
  for (uint32_t i = 0; i < width * height; ++i) {
    uint8_t* p = c.data.data() + i * c.point_step;
    const bool hole = i % 5 == 3;
    for (int k = 0; k < 3; ++k) {
      const float v = hole ? NAN : u(rng);
      std::memcpy(p + 4 * k, &v, 4);
    }
    const double range = 0.125 * i - 3.0;
    std::memcpy(p + 16, &range, 8);
    const uint16_t ring = static_cast<uint16_t>(65535 - i);
    std::memcpy(p + 24, &ring, 2);
    p[26] = static_cast<uint8_t>(static_cast<int8_t>(-100 + static_cast<int>(i % 200)));
    p[27] = static_cast<uint8_t>(i * 7);
    for (int k = 0; k < 3; ++k) {
      const float n = u(rng);
      std::memcpy(p + 28 + 4 * k, &n, 4);
    }
    const int32_t t = -1000000 * static_cast<int32_t>(i);
    std::memcpy(p + 40, &t, 4);
    const uint32_t id = 4000000000u + i;
    std::memcpy(p + 44, &id, 4);
    const int16_t gain = static_cast<int16_t>(-32768 + 100 * static_cast<int>(i));
    std::memcpy(p + 48, &gain, 2);
  }
  return c;
}

// Field by field, point by point (padding bytes are no value: PCL leaves what it likes there).
// NaN equals NaN: a no-return pixel stays one.
void expect_same_cloud(const sensors::RecordedCloud& mine, const pcl::PCLPointCloud2& pcl_read, const std::string& what) {
  ASSERT_EQ(mine.width, pcl_read.width) << what;
  ASSERT_EQ(mine.height, pcl_read.height) << what;
  ASSERT_EQ(mine.point_step, pcl_read.point_step) << what;
  ASSERT_EQ(mine.row_step, pcl_read.row_step) << what;
  std::vector<const pcl::PCLPointField*> named;
  for (const auto& f : pcl_read.fields)
    if (f.name != "_") named.push_back(&f);
  ASSERT_EQ(mine.fields.size(), named.size()) << what;
  for (size_t k = 0; k < named.size(); ++k) {
    const pcl::PCLPointField& f = *named[k];
    EXPECT_EQ(mine.fields[k].name, f.name) << what;
    EXPECT_EQ(mine.fields[k].offset, f.offset) << what << " " << f.name;
    EXPECT_EQ(mine.fields[k].datatype, f.datatype) << what << " " << f.name;
    EXPECT_EQ(mine.fields[k].count, f.count) << what << " " << f.name;
    const uint32_t size = static_cast<uint32_t>(pcl::getFieldSize(f.datatype));
    for (uint32_t i = 0; i < mine.width * mine.height; ++i)
      for (uint32_t c = 0; c < f.count; ++c) {
        const uint8_t* a = mine.data.data() + i * mine.point_step + f.offset + c * size;
        const uint8_t* b = pcl_read.data.data() + i * pcl_read.point_step + f.offset + c * size;
        if (f.datatype == perception::FLOAT32) {
          float x, y;
          std::memcpy(&x, a, 4);
          std::memcpy(&y, b, 4);
          if (std::isnan(x) && std::isnan(y)) continue;
          ASSERT_EQ(x, y) << what << " point " << i << " " << f.name;
        } else {
          ASSERT_EQ(std::memcmp(a, b, size), 0) << what << " point " << i << " " << f.name;
        }
      }
  }
}
}  // namespace

// palpate reads PCD itself (pcd_reader.hpp says why): on every file PCL's own writers make —
// ascii, binary, binary_compressed; organized and not; all eight datatypes, a COUNT 3 field,
// padding — it gives what PCL's reader gives.
TEST(CloudFiles, PcdReaderAgreesWithPclOnPclsOwnFiles) {
  TempDir d;
  for (const auto& [w, h] : std::vector<std::pair<uint32_t, uint32_t>>{{7, 5}, {40, 1}, {1, 1}}) {
    const pcl::PCLPointCloud2 cloud = every_datatype_cloud(w, h);
    for (const std::string encoding : {"ascii", "binary", "binary_compressed"}) {
      const std::string what = encoding + " " + std::to_string(w) + "x" + std::to_string(h);
      const std::string f = d.file(encoding + ".pcd");
      pcl::PCDWriter writer;
      const int rc = encoding == "ascii"    ? writer.writeASCII(f, cloud, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), 10)
                   : encoding == "binary"   ? writer.writeBinary(f, cloud)
                                            : writer.writeBinaryCompressed(f, cloud);
      ASSERT_EQ(rc, 0) << what;
      pcl::PCLPointCloud2 by_pcl;
      ASSERT_EQ(pcl::PCDReader().read(f, by_pcl), 0) << what;
      expect_same_cloud(sensors::load_cloud_file(f), by_pcl, what);
    }
  }
  // And a typical camera frame through the templated writers (pcl::PointXYZRGBNormal: padding
  // inside the point, PCL's own field order).
  pcl::PointCloud<pcl::PointXYZRGBNormal> frame(16, 12);
  for (size_t i = 0; i < frame.size(); ++i) {
    frame[i].x = 0.01f * (i % 16);
    frame[i].y = 0.01f * (i / 16);
    frame[i].z = i % 9 == 0 ? NAN : 0.2f + 0.001f * i;
    frame[i].rgba = 0xff000000u | static_cast<uint32_t>(i * 1234567);
    frame[i].normal_z = -1;
    frame[i].curvature = 0.5f;
  }
  for (const int encoding : {0, 1, 2}) {
    const std::string f = d.file("frame.pcd");
    ASSERT_EQ(encoding == 0 ? pcl::io::savePCDFileASCII(f, frame)
              : encoding == 1 ? pcl::io::savePCDFileBinary(f, frame)
                              : pcl::io::savePCDFileBinaryCompressed(f, frame), 0);
    pcl::PCLPointCloud2 by_pcl;
    ASSERT_EQ(pcl::PCDReader().read(f, by_pcl), 0);
    expect_same_cloud(sensors::load_cloud_file(f), by_pcl, "PointXYZRGBNormal encoding " + std::to_string(encoding));
  }
}

TEST(CloudFiles, LzfDecodesPclsCompressionAndRefusesBrokenRuns) {
  std::mt19937 rng(3);
  std::vector<uint8_t> plain(20000);
  for (size_t i = 0; i < plain.size(); ++i) plain[i] = i % 1000 < 600 ? static_cast<uint8_t>(i % 13) : static_cast<uint8_t>(rng());
  std::vector<uint8_t> packed(plain.size() * 2);
  const unsigned n = pcl::lzfCompress(plain.data(), static_cast<unsigned>(plain.size()), packed.data(),
                                      static_cast<unsigned>(packed.size()));
  ASSERT_GT(n, 0u);
  ASSERT_LT(n, plain.size());  // it did compress: back references are exercised
  std::vector<uint8_t> out(plain.size());
  ASSERT_TRUE(sensors::lzf_decompress(packed.data(), n, out.data(), out.size()));
  EXPECT_EQ(out, plain);
  EXPECT_FALSE(sensors::lzf_decompress(packed.data(), n - 1, out.data(), out.size()));  // truncated
  EXPECT_FALSE(sensors::lzf_decompress(packed.data(), n, out.data(), out.size() - 1));  // more than room
  std::vector<uint8_t> bigger(plain.size() + 1);
  EXPECT_FALSE(sensors::lzf_decompress(packed.data(), n, bigger.data(), bigger.size()));  // fewer than claimed
  const uint8_t before_start[] = {0x00, 'a', 0x20, 0x05};  // 1 literal, then a reference 6 back
  EXPECT_FALSE(sensors::lzf_decompress(before_start, sizeof before_start, out.data(), 8));
  const uint8_t long_literal[] = {0x1f, 'a'};  // a 32-byte run with 1 byte
  EXPECT_FALSE(sensors::lzf_decompress(long_literal, sizeof long_literal, out.data(), 32));
  const uint8_t overlap[] = {0x01, 'a', 'b', 0x40, 0x01};  // "ab", then 4 bytes from 2 back: "ababab"
  ASSERT_TRUE(sensors::lzf_decompress(overlap, sizeof overlap, out.data(), 6));
  EXPECT_EQ(std::string(out.begin(), out.begin() + 6), "ababab");
}

// Fuzzing finding 11 (fuzz/regressions/cloud_file/*_body_pcd): PCL 1.13's reader crashed on a
// binary body that begins with FIELDS or COLUMNS, and on binary_compressed bodies beginning with
// '#' or 'F' — bytes that no header check can see. palpate's reader takes the first as the
// bytes of the points they are, and names what is wrong with the second.
TEST(CloudFiles, PcdBodiesThatLookLikeHeadersAreData) {
  TempDir d;
  const std::string header = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n";
  for (const std::string body : {"FIELDS x y z\nSIZE 4 4 4\nTYP", "COLUMNS x y z\nSIZE 4 4 4\nTY"}) {
    write(d.file("binary.pcd"), header + "DATA binary\n" + body);
    const sensors::RecordedCloud c = sensors::load_cloud_file(d.file("binary.pcd"));
    ASSERT_EQ(c.data.size(), 24u);
    EXPECT_EQ(std::string(c.data.begin(), c.data.end()), body.substr(0, 24));
  }
  write(d.file("hash.pcd"), header + "DATA binary_compressed\n# .PCD v0.7 - Point Cloud Data file format\n");
  EXPECT_NE(error_of(d.file("hash.pcd")).find("hash.pcd: PCD binary_compressed body declares 1981826115 bytes uncompressed; "
                                              "the header's 2 points of 12 bytes are 24"),
            std::string::npos)
      << error_of(d.file("hash.pcd"));
  std::string sizes(8, '\0');
  sizes[0] = 10;  // 10 compressed bytes, 24 uncompressed, and LZF that refers before its start
  sizes[4] = 24;
  write(d.file("lzf.pcd"), header + "DATA binary_compressed\n" + sizes + std::string("\x00" "F\xe0\xff\xff" "FIELDS", 11));
  EXPECT_NE(error_of(d.file("lzf.pcd")).find("lzf.pcd: PCD binary_compressed data does not decompress to its 24 bytes"),
            std::string::npos)
      << error_of(d.file("lzf.pcd"));
  sizes[0] = 100;
  write(d.file("claims.pcd"), header + "DATA binary_compressed\n" + sizes + "F");
  EXPECT_NE(error_of(d.file("claims.pcd")).find("declares 100 compressed bytes; it holds 1"), std::string::npos);
}

TEST(CloudFiles, PcdValuesAndCountsAreChecked) {
  TempDir d;
  const std::string xyz = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  const auto err = [&](const std::string& name, const std::string& text) {
    write(d.file(name), text);
    return error_of(d.file(name));
  };
  EXPECT_NE(err("points.pcd", xyz + "WIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n4 5 6\n7 8 9\n")
                .find("points.pcd: PCD POINTS 3 is not WIDTH x HEIGHT (2 x 1)"),
            std::string::npos);
  EXPECT_NE(err("half.pcd", "FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA binary\n0123456789")
                .find("half.pcd: PCD field 'z': TYPE F SIZE 2 has no PointCloud2 datatype"),
            std::string::npos);
  EXPECT_NE(err("long.pcd", "FIELDS x y z t\nSIZE 4 4 4 8\nTYPE F F F I\nWIDTH 1\nDATA binary\n01234567890123456789")
                .find("PCD field 't': TYPE I SIZE 8 has no PointCloud2 datatype"),
            std::string::npos);
  EXPECT_NE(err("word.pcd", xyz + "WIDTH 2\nDATA ascii\n1 2 3\n4 five 6\n")
                .find("word.pcd: PCD ascii point 2: 'five' is not a F32 value for field 'y'"),
            std::string::npos);
  EXPECT_NE(err("few.pcd", xyz + "WIDTH 3\nDATA ascii\n1 2 3\n\n4 5 6\n                   \n").find("few.pcd: PCD ascii body has 2 points, the header declares 3"),
            std::string::npos);
  EXPECT_NE(err("short.pcd", xyz + "WIDTH 2\nDATA ascii\n1 2 3\n4 5          \n").find("PCD ascii point 2 has 2 values, the header declares 3"),
            std::string::npos);
  EXPECT_NE(err("byte.pcd", "FIELDS x y z v\nSIZE 4 4 4 1\nTYPE F F F U\nWIDTH 1\nDATA ascii\n1 2 3 256\n")
                .find("'256' is not a U8 value for field 'v'"),
            std::string::npos);
  EXPECT_NE(err("zero.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\nWIDTH 1\nDATA ascii\n1 2 3\n").find("PCD COUNT of field 'y' is 0"),
            std::string::npos);
  EXPECT_NE(err("wide.pcd", xyz + "WIDTH 4294967296\nHEIGHT 0\nDATA binary\n").find("does not fit a PointCloud2"), std::string::npos);
  // Finding 14 (fuzz/regressions/cloud_file/zero_points_binary_pcd: UBSan, a null pointer to
  // memcpy for a cloud of no points): no points is the layout check's named error.
  EXPECT_NE(err("empty_binary.pcd", xyz + "WIDTH 0\nHEIGHT 24\nDATA binary\n").find("point cloud: no points (width 0, height 24)"),
            std::string::npos);
  EXPECT_NE(err("padding.pcd", "FIELDS _\nSIZE 4\nTYPE F\nWIDTH 1\nDATA binary\n0123").find("PCD FIELDS name no field, only padding"),
            std::string::npos);
  for (const std::string data : {"binary", "ascii", "binary_compressed"})
    EXPECT_NE(err("none.pcd", xyz + "WIDTH 0\nHEIGHT 24\nDATA " + data + "\n" + std::string(8, '\0'))
                  .find("none.pcd: point cloud: no points (width 0, height 24)"),
              std::string::npos)
        << data;
  // Values PCL writes and reads: nan (no return), exponents, signs, the integer bounds.
  write(d.file("ok.pcd"), "FIELDS x y z d v w\nSIZE 4 4 4 8 1 2\nTYPE F F F F I U\nWIDTH 2\nDATA ascii\n"
                          "nan nan nan nan -128 65535\r\n+1.5e-3 -2 3.25 -7e300 127 0\n");
  const sensors::RecordedCloud ok = sensors::load_cloud_file(d.file("ok.pcd"));
  ASSERT_EQ(ok.point_step, 23u);
  float x1 = 0;
  double d1 = 0;
  std::memcpy(&x1, ok.data.data() + 23, 4);
  std::memcpy(&d1, ok.data.data() + 23 + 12, 8);
  EXPECT_FLOAT_EQ(x1, 1.5e-3f);
  EXPECT_DOUBLE_EQ(d1, -7e300);
  EXPECT_EQ(static_cast<int8_t>(ok.data[20]), -128);
  EXPECT_EQ(ok.data[21] | ok.data[22] << 8, 65535);
  float x0 = 0;
  std::memcpy(&x0, ok.data.data(), 4);
  EXPECT_TRUE(std::isnan(x0));
}
