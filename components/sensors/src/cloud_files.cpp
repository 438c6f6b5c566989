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
// without a FIELDS line, is a SIGSEGV inside PCL (found by the tests). So the header is
// checked here first: the keys PCL needs, up to a DATA line it knows.
void check_pcd_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  bool fields = false, size = false, type = false, width = false;
  for (int n = 0; n < 1000 && std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#') continue;
    const std::string key = line.substr(0, line.find_first_of(" \t\r"));
    const std::string rest = line.size() > key.size() ? line.substr(key.size() + 1) : "";
    // Blanks are no value: "FIELDS " named no field, and PCL dereferenced the empty list
    // (found by fuzzing).
    const bool value = rest.find_first_not_of(" \t\r") != std::string::npos;
    fields |= key == "FIELDS" && value;
    size |= key == "SIZE" && value;
    type |= key == "TYPE" && value;
    width |= key == "WIDTH" && value;
    if (key == "DATA") {
      if (!fields || !size || !type || !width)
        throw CloudFileError("cloud file " + path + ": PCD header lacks " +
                             std::string(!fields ? "FIELDS" : !size ? "SIZE" : !type ? "TYPE" : "WIDTH"));
      if (rest.rfind("ascii", 0) != 0 && rest.rfind("binary", 0) != 0)
        throw CloudFileError("cloud file " + path + ": PCD DATA '" + rest + "' is not ascii, binary or binary_compressed");
      return;
    }
  }
  throw CloudFileError("cloud file " + path + ": not a PCD file (no header ending in a DATA line)");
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
