// PointCloud2 layouts → xyz points, and point clouds → scene meshes (PCL). No DDS: the
// component passes the message's fields in a CloudView, so a test or a file player can too.
//
// Accepted: organized (height > 1) and unorganized clouds; x, y, z as FLOAT32 or FLOAT64 at
// any offsets, with any other fields; little-endian, or big-endian on a big-endian host.
// Everything else is a CloudError naming what is wrong.
#pragma once

#include <palpate/geometry/triangle_mesh.hpp>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <initializer_list>
#include <type_traits>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate::perception {

class CloudError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// PointField datatypes (sensor_msgs/PointField).
enum : uint8_t { INT8 = 1, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 };

struct CloudField {
  std::string name;
  uint32_t offset = 0;
  uint8_t datatype = 0;
  uint32_t count = 1;
};

struct CloudView {
  uint32_t height = 0, width = 0, point_step = 0, row_step = 0;
  bool is_bigendian = false;
  std::vector<CloudField> fields;
  const uint8_t* data = nullptr;
  size_t size = 0;
};

struct XyzLayout {
  uint32_t offset[3] = {0, 0, 0};
  bool f64 = false;  ///< all three FLOAT64 (else all FLOAT32)
};

/// The view of a sensor_msgs/PointCloud2 message (any generated type with ROS 2's field
/// names; no DDS header needed here). Points into the message's data: keep it alive.
template <class PointCloud2>
CloudView view_of(const PointCloud2& c) {
  CloudView v;
  v.height = c.height();
  v.width = c.width();
  v.point_step = c.point_step();
  v.row_step = c.row_step();
  v.is_bigendian = c.is_bigendian();
  for (const auto& f : c.fields()) v.fields.push_back({f.name(), f.offset(), f.datatype(), f.count()});
  v.data = c.data().data();
  v.size = c.data().size();
  return v;
}

/// Sets a PointCloud2's layout to consecutive FLOAT32 fields `names` (e.g. x, y, z) for an
/// organized width × height cloud, little-endian, not dense, its data sized (not filled).
template <class PointCloud2>
void set_float32_layout(PointCloud2& m, std::initializer_list<const char*> names, uint32_t width, uint32_t height) {
  const uint32_t step = 4 * static_cast<uint32_t>(names.size());
  m.height(height);
  m.width(width);
  m.point_step(step);
  m.row_step(step * width);
  m.is_bigendian(false);
  m.is_dense(false);
  m.fields().clear();
  uint32_t offset = 0;
  for (const char* name : names) {
    typename std::decay_t<decltype(m.fields())>::value_type f;
    f.name(name);
    f.offset(offset);
    f.datatype(FLOAT32);
    f.count(1);
    m.fields().push_back(f);
    offset += 4;
  }
  m.data().resize(static_cast<size_t>(step) * width * height);
}

/// Throws CloudError: no points, missing x/y/z, mixed or non-float x/y/z types, a field
/// running past point_step, row_step < width·point_step, data size ≠ height·row_step,
/// big-endian data on a little-endian host.
XyzLayout check_layout(const CloudView& cloud);

/// The points, organized as in the message (width × height); non-finite → NaN. Reuses `out`.
void extract_xyz(const CloudView& cloud, const XyzLayout& layout, pcl::PointCloud<pcl::PointXYZ>& out);

struct MeshingOptions {
  bool crop = false;
  Eigen::Vector3f crop_min = Eigen::Vector3f::Constant(-1), crop_max = Eigen::Vector3f::Constant(1);  ///< sensor frame (m)
  double voxel_m = 0;          ///< unorganized: voxel grid leaf (0 = off)
  int outlier_k = 0;           ///< unorganized: statistical outlier removal neighbours (0 = off)
  double outlier_std = 1.0;
  int bin_px = 1;              ///< organized: average n × n pixel blocks into one point first (1 = off)
  int organized_step = 1;      ///< organized: mesh every n-th pixel (OrganizedFastMesh pixel step)
  bool stable_topology = false;  ///< organized: fixed quad diagonals (else adaptive cut), see mesh_cloud
  int smooth_px = 2;           ///< organized: mean depth over (2n+1)² valid neighbours (0 = off)
  double smooth_max_jump_m = 0.005;  ///< ...that are within this depth of the pixel (keeps edges)
  double max_edge_m = 0.01;    ///< organized: drop triangles with a longer edge (depth jumps)
  double greedy_radius_m = 0.01;  ///< unorganized: greedy projection search radius
};

struct StageTimes {
  double filter_s = 0, mesh_s = 0, clean_s = 0;
};

/// Meshes a cloud in the sensor frame: organized → OrganizedFastMesh (triangles), else
/// filters + normals + greedy projection. NaN vertices and the triangles that use them are
/// removed. Throws CloudError if nothing is left, or only zero-area triangles.
geometry::TriangleMesh mesh_cloud(const pcl::PointCloud<pcl::PointXYZ>& cloud, const MeshingOptions& options,
                                   StageTimes* times = nullptr);

}  // namespace palpate::perception
