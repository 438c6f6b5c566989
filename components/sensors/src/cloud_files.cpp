#include <palpate/sensors/cloud_files.hpp>

#include "pcd_reader.hpp"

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
// says, without complaint, and it allocates what an element's count declares before it reads
// any of it: "element vertex -4" asked for 32 GB (fuzzing finding 13). So the header is checked
// here first — PLY's own lines only, counts that are numbers, property types PLY has — and so
// is the least body the elements need (binary: every scalar's bytes and each list's count;
// ascii: two characters a value), so the error names the problem.
void check_ply_header(const std::string& path) {
  static const std::map<std::string, int> sizes = {
      {"char", 1},  {"uchar", 1},  {"short", 2},  {"ushort", 2},  {"int", 4},    {"uint", 4},
      {"float", 4}, {"double", 8}, {"int8", 1},   {"uint8", 1},   {"int16", 2},  {"uint16", 2},
      {"int32", 4}, {"uint32", 4}, {"float32", 4}, {"float64", 8}};
  const auto fail = [&](const std::string& what) { throw CloudFileError("cloud file " + path + ": " + what); };
  std::ifstream in(path, std::ios::binary);
  std::string text;
  if (!std::getline(in, text) || text.rfind("ply", 0) != 0) fail("not a PLY file (no 'ply' magic)");
  const auto type_size = [&](const std::string& t, size_t line_no) {
    const auto it = sizes.find(t);
    if (it == sizes.end()) fail("PLY header line " + std::to_string(line_no) + ": '" + t.substr(0, 32) + "' is no PLY type");
    return it->second;
  };
  std::string format;
  struct Element {
    std::string name;
    uint64_t count = 0, min_bytes = 0, values = 0;
  };
  std::vector<Element> elements;
  for (size_t line_no = 2; line_no <= 10000 && std::getline(in, text); ++line_no) {
    std::istringstream line(text);
    std::string key;
    line >> key;
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      if (format.empty()) fail("PLY header has no format line");
      const std::streamoff body_start = in.tellg();
      std::error_code ec;
      const uintmax_t file_bytes = fs::file_size(path, ec);
      const long double body = ec || body_start < 0 || static_cast<uintmax_t>(body_start) > file_bytes
                                   ? 0.0L
                                   : static_cast<long double>(file_bytes - static_cast<uintmax_t>(body_start));
      long double least = 0;
      for (const Element& e : elements) {
        if (e.count > 0 && e.values == 0) fail("PLY element '" + e.name + "' has " + std::to_string(e.count) + " items and no property");
        least += static_cast<long double>(e.count) * (format == "ascii" ? 2.0L * e.values : e.min_bytes);
      }
      if (least > body + (format == "ascii" ? 1 : 0))  // ascii: the last value needs no separator
        fail("PLY header declares elements of at least " + std::to_string(static_cast<uint64_t>(least)) +
             " bytes, more than its " + std::to_string(static_cast<uint64_t>(body)) + "-byte body holds");
      return;
    }
    std::vector<std::string> t;
    for (std::string w; line >> w;) t.push_back(w);
    if (key == "format") {
      if (t.empty() || (t[0] != "ascii" && t[0] != "binary_little_endian" && t[0] != "binary_big_endian"))
        fail("PLY format '" + (t.empty() ? std::string() : t[0].substr(0, 32)) + "' is not ascii or binary");
      format = t[0];
    } else if (key == "element") {
      if (t.size() != 2 || t[1].empty() || t[1].size() > 12 || t[1].find_first_not_of("0123456789") != std::string::npos)
        fail("PLY header line " + std::to_string(line_no) + ": an element is 'element NAME COUNT'");
      elements.push_back({t[0].substr(0, 32), std::stoull(t[1]), 0, 0});
    } else if (key == "property") {
      if (elements.empty()) fail("PLY header line " + std::to_string(line_no) + ": a property before any element");
      Element& e = elements.back();
      if (!t.empty() && t[0] == "list") {
        if (t.size() != 4) fail("PLY header line " + std::to_string(line_no) + ": a list is 'property list COUNT_TYPE TYPE NAME'");
        e.min_bytes += type_size(t[1], line_no);
        type_size(t[2], line_no);
      } else {
        if (t.size() != 2) fail("PLY header line " + std::to_string(line_no) + ": a property is 'property TYPE NAME'");
        e.min_bytes += type_size(t[0], line_no);
      }
      e.values += 1;
    } else {
      fail("PLY header line " + std::to_string(line_no) + ": '" + key.substr(0, 32) + "' is no PLY header line");
    }
  }
  fail("PLY header has no end_header");
}

// The whole file: PCD's header and body are parsed from memory, every count checked against it.
std::string read_file(const std::string& path) {
  constexpr uintmax_t kMaxFileBytes = uintmax_t{4} << 30;  // an ascii PCD of the largest cloud read_pcd takes
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw CloudFileError("cloud file " + path + ": " + ec.message());
  if (size > kMaxFileBytes)
    throw CloudFileError("cloud file " + path + ": " + std::to_string(size) + " bytes, more than palpate reads");
  std::ifstream in(path, std::ios::binary);
  std::string bytes(size, '\0');
  if (!in.read(bytes.data(), static_cast<std::streamsize>(size)))
    throw CloudFileError("cloud file " + path + ": could not read it");
  return bytes;
}

// PLY through PCL (its PLY parser has not failed under fuzzing, unlike its PCD reader).
RecordedCloud read_ply(const std::string& path) {
  pcl::PCLPointCloud2 c;
  // PCL reports its reasons on the console; we report one error naming the file.
  const pcl::console::VERBOSITY_LEVEL verbosity = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  int rc = -1;
  try {
    rc = pcl::PLYReader().read(path, c);
  } catch (const std::exception& e) {
    pcl::console::setVerbosityLevel(verbosity);
    throw CloudFileError("cloud file " + path + ": " + e.what());
  }
  pcl::console::setVerbosityLevel(verbosity);
  if (rc < 0) throw CloudFileError("cloud file " + path + ": PCL could not read it (malformed or truncated)");
  if (c.is_bigendian) throw CloudFileError("cloud file " + path + ": big-endian data");
  RecordedCloud r;
  r.file = path;
  r.height = c.height;
  r.width = c.width;
  r.point_step = c.point_step;
  r.row_step = c.row_step;
  for (const auto& f : c.fields) r.fields.push_back({f.name, f.offset, f.datatype, f.count});
  r.data = std::move(c.data);
  return r;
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
  RecordedCloud r;
  if (ext == ".pcd") {
    r = read_pcd(path, read_file(path));
  } else {
    check_ply_header(path);
    r = read_ply(path);
  }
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
