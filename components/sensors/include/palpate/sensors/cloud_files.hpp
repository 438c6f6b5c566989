// Recorded point clouds: PCD and PLY files in, PointCloud2-shaped clouds out (and the
// other way, to record a simulated camera). No DDS: the player component and the
// recording tool share this.
//
// A file keeps its layout: every field PCL reads (x, y, z and any others) at its offsets,
// organized clouds (PCD width × height) stay organized. A file that PCL cannot read, or
// whose x/y/z break the sensor contract (palpate::perception::check_layout), is a
// CloudFileError naming the file and the problem.
#pragma once

#include <palpate/perception/point_cloud.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate::sensors {

class CloudFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A cloud as a PointCloud2 carries it (little-endian).
struct RecordedCloud {
  std::string file;
  uint32_t height = 0, width = 0, point_step = 0, row_step = 0;
  std::vector<perception::CloudField> fields;
  std::vector<uint8_t> data;
  perception::CloudView view() const;
};

/// Reads one .pcd or .ply file (by extension, case-insensitive).
RecordedCloud load_cloud_file(const std::string& path);

/// `path` is a file, or a directory whose *.pcd / *.ply files are taken in name order.
/// Throws CloudFileError if it does not exist or holds no cloud file.
std::vector<std::string> list_cloud_files(const std::string& path);

/// Writes an organized xyz cloud (3 floats per point, row-major, NaN = no return) as binary
/// PCD or PLY, by the extension of `path`.
void save_cloud_file(const std::string& path, const std::vector<float>& xyz, uint32_t width, uint32_t height);

}  // namespace palpate::sensors
