// PointCloud2 from the wire to a scene mesh: the perception component's path for every cloud
// (perception_component.cpp, process()): the CDR decode, view_of, check_layout, extract_xyz and
// mesh_cloud (organized: binning, smoothing, OrganizedFastMesh; unorganized: crop, voxel grid,
// outlier removal, normals, greedy projection).
//
// Input: bytes 0-1 pick the meshing options within the component's parameter bounds, the rest
// is a sensor_msgs/PointCloud2 sample (encapsulation header + CDR).
// Allowed: an undecodable sample; perception::CloudError from the layout check or the meshing
// (the component counts it as a rejected cloud). Checked: a mesh that comes out validates.
#include "fuzz_support.hpp"

#include <palpate/msgs.hpp>
#include <palpate/perception/point_cloud.hpp>

namespace {
using PointCloud2 = sensor_msgs::msg::dds_::PointCloud2_;
using namespace palpate;

perception::MeshingOptions options_from(uint8_t a, uint8_t b) {
  perception::MeshingOptions o;  // the component's defaults, then the picks
  o.crop_min = {-1, -1, 0};
  o.crop_max = {1, 1, 2};
  o.organized_step = 1 + (a & 0x0F);         // 1..16
  o.bin_px = 1 + (a >> 4);                   // 1..16
  o.smooth_px = b % 9;                       // 0..8
  o.stable_topology = b & 0x10;
  o.crop = b & 0x20;
  o.outlier_k = (b & 0x40) ? 8 : 0;
  o.voxel_m = (b & 0x80) ? 0.002 : 0;
  o.max_edge_m = (a & 0x01) ? 0.01 : 1.0;
  return o;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const perception::MeshingOptions options = options_from(data[0], data[1]);
  PointCloud2 cloud;
  if (!dds::type_support<PointCloud2>().deserialize(data + 2, size - 2, &cloud)) return 0;
  const perception::CloudView view = perception::view_of(cloud);
  pcl::PointCloud<pcl::PointXYZ> points;
  geometry::TriangleMesh mesh;
  try {
    const perception::XyzLayout layout = perception::check_layout(view);
    perception::extract_xyz(view, layout, points);
    if (points.size() != static_cast<size_t>(view.width) * view.height)
      fuzz::finding("extract_xyz made " + std::to_string(points.size()) + " points of a " + std::to_string(view.width) +
                    " x " + std::to_string(view.height) + " cloud");
    mesh = perception::mesh_cloud(points, options);
  } catch (const perception::CloudError&) {
    return 0;
  } catch (...) {
    fuzz::unexpected_exception("perception (check_layout, extract_xyz, mesh_cloud)");
  }
  try {
    geometry::validate(mesh, "sensed mesh");
  } catch (const geometry::MeshError& e) {
    fuzz::finding(std::string("mesh_cloud returned a mesh that does not validate: ") + e.what());
  }
  return 0;
}
