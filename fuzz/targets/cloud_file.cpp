// Recorded point-cloud files: sensors::load_cloud_file, what palpate::CloudPlayer and the
// sensor-swap launch files read — palpate's own PCD reader (header, ascii / binary / LZF
// binary_compressed body; it replaced PCL's PCDReader after finding 11), or the PLY header
// check and PCL's PLYReader, then perception::check_layout, then extract_xyz as the player
// publishes it.
//
// Input: byte 0 picks the extension (even .pcd, odd .ply), the rest is the file.
// Allowed: sensors::CloudFileError naming the file.
#include "fuzz_support.hpp"

#include <palpate/sensors/cloud_files.hpp>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string path = palpate::fuzz::write_scratch(data[0] & 1 ? "cloud.ply" : "cloud.pcd", data + 1, size - 1);
  try {
    const palpate::sensors::RecordedCloud c = palpate::sensors::load_cloud_file(path);
    const palpate::perception::CloudView v = c.view();
    pcl::PointCloud<pcl::PointXYZ> points;
    palpate::perception::extract_xyz(v, palpate::perception::check_layout(v), points);
  } catch (const palpate::sensors::CloudFileError&) {
    return 0;
  } catch (...) {
    palpate::fuzz::unexpected_exception("sensors::load_cloud_file");
  }
  return 0;
}
