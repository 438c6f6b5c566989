#include <palpate/sensors/cloud_files.hpp>

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

namespace palpate::sensors {
namespace fs = std::filesystem;

namespace {
std::string extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

// PCL's PLY parser reads a header without end_header, or a body shorter than the header
// says, without complaint (and assimp hangs on them): check what we can before handing
// the file over, so the error names the problem.
void check_ply_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0)
    throw CloudFileError("cloud file " + path + ": not a PLY file (no 'ply' magic)");
  for (int n = 0; n < 10000 && std::getline(in, line); ++n)
    if (line.rfind("end_header", 0) == 0) return;
  throw CloudFileError("cloud file " + path + ": PLY header has no end_header");
}

// PCL 1.13's PCDReader dereferences a field list it never found: an empty file, or one
// without a FIELDS line, is a SIGSEGV inside PCL (found by the tests), and so is a header whose
// first line is no PCD key ("X", or blanks; found by fuzzing). And it allocates the data the
// header declares before reading any: "COUNT 1 99999999999 1" in a 300-byte file took it past
// 2 GB (found by fuzzing). So the header is checked here first: PCD's keys only, those PCL
// needs, one SIZE (1, 2, 4 or 8), TYPE and COUNT per field, up to a DATA line it knows, and a
// declared size the body can hold (binary: every byte; ascii: two characters a value at least;
// binary_compressed: LZF expands at most ~100 times).
void check_pcd_header(const std::string& path) {
  static const std::set<std::string> keys = {"VERSION", "FIELDS", "SIZE", "TYPE", "COUNT",
                                             "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  const auto fail = [&](const std::string& what) { throw CloudFileError("cloud file " + path + ": " + what); };
  const auto tokens = [](const std::string& text) {
    std::istringstream ss(text);
    std::vector<std::string> out;
    for (std::string t; ss >> t;) out.push_back(t);
    return out;
  };
  const auto number = [&](const std::string& t, const std::string& key) {
    if (t.empty() || t.size() > 12 || t.find_first_not_of("0123456789") != std::string::npos)
      fail("PCD " + key + " '" + t.substr(0, 32) + "' is not a count");
    return std::stoull(t);
  };
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::map<std::string, std::vector<std::string>> header;
  for (int n = 0; n < 1000 && std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#') continue;
    const std::string key = line.substr(0, line.find_first_of(" \t\r"));
    if (!keys.count(key))
      fail("not a PCD file (header line " + std::to_string(n + 1) + " has no PCD key: '" + key.substr(0, 32) + "')");
    // Blanks are no value: "FIELDS " named no field, and PCL dereferenced the empty list.
    if (key != "DATA") header[key] = tokens(line.substr(key.size()));
    if (key != "DATA") continue;
    for (const char* needed : {"FIELDS", "SIZE", "TYPE", "WIDTH"})
      if (header[needed].empty()) fail(std::string("PCD header lacks ") + needed);
    const std::string data = tokens(line.substr(key.size())).empty() ? "" : tokens(line.substr(key.size()))[0];
    if (data != "ascii" && data != "binary" && data != "binary_compressed")
      fail("PCD DATA '" + line.substr(key.size()) + "' is not ascii, binary or binary_compressed");
    const size_t fields = header["FIELDS"].size();
    if (header["COUNT"].empty()) header["COUNT"].assign(fields, "1");
    for (const char* per_field : {"SIZE", "TYPE", "COUNT"})
      if (header[per_field].size() != fields)
        fail("PCD " + std::string(per_field) + " has " + std::to_string(header[per_field].size()) + " entries for " +
             std::to_string(fields) + " FIELDS");
    uint64_t point_step = 0, values = 0;
    for (size_t i = 0; i < fields; ++i) {
      const uint64_t size = number(header["SIZE"][i], "SIZE"), count = number(header["COUNT"][i], "COUNT");
      if (size != 1 && size != 2 && size != 4 && size != 8) fail("PCD SIZE " + header["SIZE"][i] + " is not 1, 2, 4 or 8");
      point_step += size * count;  // ≤ 8 × 10^12 per field: no overflow below 10^6 fields
      values += count;
    }
    const uint64_t width = number(header["WIDTH"][0], "WIDTH");
    const uint64_t height = header["HEIGHT"].empty() ? 1 : number(header["HEIGHT"][0], "HEIGHT");
    const std::streampos body_start = in.tellg();
    in.seekg(0, std::ios::end);
    const long double body = body_start < 0 ? 0.0L : static_cast<long double>(in.tellg() - body_start);
    const long double points = static_cast<long double>(width) * height;
    const long double declared = points * point_step;
    const bool fits = data == "binary" ? declared <= body
                    : data == "ascii"  ? points * values * 2 <= body + 1
                                       : declared <= 100 * body;
    if (!fits)
      fail("PCD header declares " + std::to_string(width) + " x " + std::to_string(height) + " points of " +
           std::to_string(point_step) + " bytes, more than its " + std::to_string(static_cast<uint64_t>(body)) +
           "-byte " + data + " body holds");
    return;
  }
  fail("not a PCD file (no header ending in a DATA line)");
}
}  // namespace

perception::CloudView RecordedCloud::view() const {
  perception::CloudView v;
  v.height = height;
  v.width = width;
  v.point_step = point_step;
  v.row_step = row_step;
  v.fields = fields;
  v.data = data.data();
  v.size = data.size();
  return v;
}

RecordedCloud load_cloud_file(const std::string& path) {
  if (!fs::is_regular_file(path)) throw CloudFileError("cloud file " + path + ": no such file");
  const std::string ext = extension(path);
  if (ext != ".pcd" && ext != ".ply")
    throw CloudFileError("cloud file " + path + ": unknown extension '" + ext + "' (expected .pcd or .ply)");
  if (ext == ".ply") check_ply_header(path);
  else check_pcd_header(path);
  pcl::PCLPointCloud2 c;
  // PCL reports its reasons on the console; we report one error naming the file.
  const pcl::console::VERBOSITY_LEVEL verbosity = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  int rc = -1;
  try {
    if (ext == ".pcd") rc = pcl::PCDReader().read(path, c);
    else rc = pcl::PLYReader().read(path, c);
  } catch (const std::exception& e) {
    pcl::console::setVerbosityLevel(verbosity);
    throw CloudFileError("cloud file " + path + ": " + e.what());
  }
  pcl::console::setVerbosityLevel(verbosity);
  if (rc < 0) throw CloudFileError("cloud file " + path + ": PCL could not read it (malformed or truncated)");
  RecordedCloud r;
  r.file = path;
  r.height = c.height;
  r.width = c.width;
  r.point_step = c.point_step;
  r.row_step = c.row_step;
  for (const auto& f : c.fields) r.fields.push_back({f.name, f.offset, f.datatype, f.count});
  r.data = std::move(c.data);
  if (c.is_bigendian) throw CloudFileError("cloud file " + path + ": big-endian data");
  try {
    perception::check_layout(r.view());
  } catch (const perception::CloudError& e) {
    throw CloudFileError("cloud file " + path + ": " + e.what());
  }
  return r;
}

std::vector<std::string> list_cloud_files(const std::string& path) {
  if (fs::is_regular_file(path)) return {path};
  if (!fs::is_directory(path)) throw CloudFileError("cloud files " + path + ": no such file or directory");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(path)) {
    const std::string ext = extension(e.path().string());
    if (e.is_regular_file() && (ext == ".pcd" || ext == ".ply")) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw CloudFileError("cloud files " + path + ": no .pcd or .ply file in the directory");
  return files;
}

void save_cloud_file(const std::string& path, const std::vector<float>& xyz, uint32_t width, uint32_t height) {
  if (xyz.size() != static_cast<size_t>(3) * width * height)
    throw CloudFileError("cloud file " + path + ": " + std::to_string(xyz.size()) + " floats for " +
                         std::to_string(width) + " x " + std::to_string(height) + " points");
  pcl::PointCloud<pcl::PointXYZ> c(width, height);
  c.is_dense = false;
  for (size_t i = 0; i < c.size(); ++i) c[i] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  const std::string ext = extension(path);
  int rc = -1;
  if (ext == ".pcd") rc = pcl::io::savePCDFileBinary(path, c);
  else if (ext == ".ply") rc = pcl::io::savePLYFileBinary(path, c);
  else throw CloudFileError("cloud file " + path + ": unknown extension '" + ext + "' (expected .pcd or .ply)");
  if (rc < 0) throw CloudFileError("cloud file " + path + ": could not write it");
}

}  // namespace palpate::sensors
