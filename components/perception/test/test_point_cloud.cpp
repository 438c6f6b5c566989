// PointCloud2 layouts (accepted and rejected, each with a message naming the problem) and
// meshing organized and unorganized clouds without NaN vertices.
#include <palpate/collision/scene_model.hpp>
#include <palpate/perception/point_cloud.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

using namespace palpate::perception;

namespace {
/// A cloud of a plane z = depth seen by a w × h grid, with x/y/z of `type` at the offsets
/// given, an extra rgb field, and every `hole`-th point NaN.
struct Built {
  CloudView view;
  std::vector<uint8_t> bytes;
};
Built plane_cloud(uint32_t w, uint32_t h, uint8_t type, std::array<uint32_t, 3> off, uint32_t point_step,
                  float depth = 0.5f, int hole = 0) {
  Built b;
  CloudView& v = b.view;
  v.width = w;
  v.height = h;
  v.point_step = point_step;
  v.row_step = w * point_step;
  v.fields = {{"x", off[0], type, 1}, {"y", off[1], type, 1}, {"z", off[2], type, 1}};
  v.fields.push_back({"rgb", point_step - 4, FLOAT32, 1});
  b.bytes.assign(static_cast<size_t>(v.row_step) * h, 0xAB);
  int k = 0;
  for (uint32_t r = 0; r < h; ++r)
    for (uint32_t c = 0; c < w; ++c, ++k) {
      uint8_t* p = b.bytes.data() + r * v.row_step + c * point_step;
      const double xyz[3] = {(c - w / 2.0) * 0.002, (r - h / 2.0) * 0.002,
                             hole && k % hole == 0 ? NAN : static_cast<double>(depth)};
      for (int a = 0; a < 3; ++a) {
        if (type == FLOAT64) std::memcpy(p + off[a], &xyz[a], 8);
        else {
          const float f = static_cast<float>(xyz[a]);
          std::memcpy(p + off[a], &f, 4);
        }
      }
    }
  v.data = b.bytes.data();
  v.size = b.bytes.size();
  return b;
}
void expect_error(const CloudView& v, const std::string& fragment) {
  try {
    check_layout(v);
    ADD_FAILURE() << "accepted; expected an error mentioning '" << fragment << "'";
  } catch (const CloudError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(PointCloudLayout, Float32AndFloat64AtAnyOffsetsWithExtraFields) {
  Built a = plane_cloud(4, 3, FLOAT32, {0, 4, 8}, 16);
  XyzLayout l = check_layout(a.view);
  EXPECT_FALSE(l.f64);
  pcl::PointCloud<pcl::PointXYZ> pts;
  extract_xyz(a.view, l, pts);
  ASSERT_EQ(pts.size(), 12u);
  EXPECT_EQ(pts.height, 3u);
  EXPECT_FLOAT_EQ(pts.points[5].z, 0.5f);
  EXPECT_FLOAT_EQ(pts.points[5].x, (1 - 2.0) * 0.002f);
  // FLOAT64, shuffled offsets (z first), padding between.
  Built b = plane_cloud(4, 3, FLOAT64, {16, 32, 0}, 48);
  l = check_layout(b.view);
  EXPECT_TRUE(l.f64);
  extract_xyz(b.view, l, pts);
  EXPECT_FLOAT_EQ(pts.points[7].y, static_cast<float>((1 - 1.5) * 0.002));
  EXPECT_FLOAT_EQ(pts.points[7].z, 0.5f);
  // Row padding (row_step > width × point_step) is allowed.
  Built c = plane_cloud(4, 3, FLOAT32, {0, 4, 8}, 16);
  c.view.row_step = 80;
  c.bytes.assign(80 * 3, 0);
  c.view.data = c.bytes.data();
  c.view.size = c.bytes.size();
  EXPECT_NO_THROW(check_layout(c.view));
}

TEST(PointCloudLayout, MalformedCloudsAreNamedErrors) {
  Built ok = plane_cloud(4, 3, FLOAT32, {0, 4, 8}, 16);
  CloudView v = ok.view;
  v.fields.erase(v.fields.begin() + 2);
  expect_error(v, "no field 'z'");
  v = ok.view;
  v.row_step = 8;
  expect_error(v, "row_step 8 < width × point_step = 64");
  v = ok.view;
  v.size -= 1;
  expect_error(v, "data holds 191 bytes, height × row_step = 192");
  v = ok.view;
  v.is_bigendian = true;
  expect_error(v, "big-endian data on a little-endian host");
  v = ok.view;
  v.fields[1].offset = 14;
  expect_error(v, "field 'y' (offset 14) runs past point_step 16");
  v = ok.view;
  v.point_step = 32;
  v.row_step = 128;
  v.fields[2].datatype = FLOAT64;
  v.size = 128 * 3;
  expect_error(v, "different datatypes");
  v = ok.view;
  v.fields[0].datatype = INT32;
  expect_error(v, "field 'x' is not FLOAT32 or FLOAT64");
  v = ok.view;
  v.fields[3].datatype = 42;
  expect_error(v, "unknown datatype 42");
  v = ok.view;
  v.width = 0;
  expect_error(v, "no points");
  v = ok.view;
  v.fields.push_back(v.fields[0]);
  expect_error(v, "field 'x' appears twice");
  v = ok.view;
  v.point_step = 0;
  expect_error(v, "point_step is 0");
}

TEST(PointCloudMesh, OrganizedCloudsMeshWithoutNanVertices) {
  Built b = plane_cloud(64, 48, FLOAT32, {0, 4, 8}, 16, 0.5f, 7);  // every 7th point NaN
  pcl::PointCloud<pcl::PointXYZ> pts;
  extract_xyz(b.view, check_layout(b.view), pts);
  EXPECT_FALSE(pts.is_dense);
  StageTimes t;
  const palpate::geometry::TriangleMesh m = mesh_cloud(pts, MeshingOptions{}, &t);
  EXPECT_GT(m.triangles.size(), 2000u);
  for (const auto& v : m.vertices) {
    ASSERT_TRUE(v.allFinite());
    EXPECT_NEAR(v.z(), 0.5, 1e-6);
  }
  for (const auto& f : m.triangles)
    for (int k = 0; k < 3; ++k) ASSERT_LT(static_cast<size_t>(f(k)), m.vertices.size());
  EXPECT_LT(m.vertices.size(), 64u * 48u) << "NaN points are not vertices";
  // The mesh is a valid collision scene, facing the camera (at the origin, looking along +z).
  palpate::collision::SceneModel scene(m);
  EXPECT_EQ(scene.report().degenerate_removed, 0u);
  int facing = 0;
  for (const auto& f : m.triangles) {
    const Eigen::Vector3d n = (m.vertices[f(1)] - m.vertices[f(0)]).cross(m.vertices[f(2)] - m.vertices[f(0)]);
    facing += n.z() < 0;
  }
  EXPECT_EQ(facing, static_cast<int>(m.triangles.size()));
  // A crop box that keeps the left half.
  MeshingOptions crop;
  crop.crop = true;
  crop.crop_min = Eigen::Vector3f(-1, -1, 0);
  crop.crop_max = Eigen::Vector3f(0, 1, 1);
  const auto half = mesh_cloud(pts, crop);
  for (const auto& v : half.vertices) EXPECT_LE(v.x(), 1e-6);
  // Depth jumps are not bridged by triangles.
  Built step = plane_cloud(32, 32, FLOAT32, {0, 4, 8}, 16, 0.5f);
  for (uint32_t r = 0; r < 32; ++r)
    for (uint32_t c = 16; c < 32; ++c) {
      const float z = 0.6f;
      std::memcpy(step.bytes.data() + r * step.view.row_step + c * 16 + 8, &z, 4);
    }
  extract_xyz(step.view, check_layout(step.view), pts);
  const auto split = mesh_cloud(pts, MeshingOptions{});
  for (const auto& f : split.triangles) {
    const double dz = std::abs(split.vertices[f(0)].z() - split.vertices[f(1)].z()) +
                      std::abs(split.vertices[f(1)].z() - split.vertices[f(2)].z());
    ASSERT_LT(dz, 1e-6) << "a triangle bridges the 10 cm depth step";
  }
}

TEST(PointCloudMesh, DepthSmoothingFlattensSensorNoiseButKeepsEdges) {
  Built b = plane_cloud(80, 60, FLOAT32, {0, 4, 8}, 16, 0.5f);
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.f, 0.0005f);
  for (size_t i = 0; i < 80u * 60u; ++i) {
    float z;
    std::memcpy(&z, b.bytes.data() + 16 * i + 8, 4);
    z += noise(rng);
    std::memcpy(b.bytes.data() + 16 * i + 8, &z, 4);
  }
  pcl::PointCloud<pcl::PointXYZ> pts;
  extract_xyz(b.view, check_layout(b.view), pts);
  const auto rms_tilt_deg = [](const palpate::geometry::TriangleMesh& m) {
    double s = 0;
    for (const auto& f : m.triangles) {
      const Eigen::Vector3d n = (m.vertices[f(1)] - m.vertices[f(0)]).cross(m.vertices[f(2)] - m.vertices[f(0)]).normalized();
      const double a = std::acos(std::min(1.0, std::abs(n.z()))) * 180 / M_PI;
      s += a * a;
    }
    return std::sqrt(s / m.triangles.size());
  };
  MeshingOptions raw;
  raw.smooth_px = 0;
  const double rough = rms_tilt_deg(mesh_cloud(pts, raw)), smooth = rms_tilt_deg(mesh_cloud(pts, MeshingOptions{}));
  std::printf("σ 0.5 mm depth noise, 2 mm pixels: triangle tilt RMS %.1f° raw, %.1f° smoothed (5×5)\n", rough, smooth);
  EXPECT_LT(smooth, rough / 3);
}

TEST(PointCloudMesh, UnorganizedCloudsMeshByGreedyProjection) {
  pcl::PointCloud<pcl::PointXYZ> pts;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.03f, 0.03f);
  for (int i = 0; i < 3000; ++i) pts.push_back(pcl::PointXYZ(u(rng), u(rng), 0.4f));
  pts.push_back(pcl::PointXYZ(NAN, 0, 0));
  MeshingOptions o;
  o.voxel_m = 0.001;
  o.greedy_radius_m = 0.006;
  StageTimes t;
  const auto m = mesh_cloud(pts, o, &t);
  EXPECT_GT(m.triangles.size(), 1000u);
  for (const auto& v : m.vertices) {
    ASSERT_TRUE(v.allFinite());
    EXPECT_NEAR(v.z(), 0.4, 1e-6);
  }
  pcl::PointCloud<pcl::PointXYZ> empty;
  empty.push_back(pcl::PointXYZ(NAN, NAN, NAN));
  EXPECT_THROW(mesh_cloud(empty, o), CloudError);
}

TEST(PointCloudMesh, CollinearPointsAreAnErrorNotAMeshOfZeroAreaTriangles) {
  // fuzz/regressions/point_cloud/collinear_2x2 (found by fuzz_point_cloud): a 2 × 2 organized
  // cloud whose four points lie on one line. OrganizedFastMesh makes two triangles of zero area
  // from it, which mesh_cloud returned; the collision scene then refused that mesh.
  const float xyz[4][3] = {{0.000f, 0, 0.3f}, {0.001f, 0, 0.3f}, {0.002f, 0, 0.3f}, {0.003f, 0, 0.3f}};
  CloudView v;
  v.width = 2;
  v.height = 2;
  v.point_step = 12;
  v.row_step = 24;
  v.fields = {{"x", 0, FLOAT32, 1}, {"y", 4, FLOAT32, 1}, {"z", 8, FLOAT32, 1}};
  v.data = reinterpret_cast<const uint8_t*>(xyz);
  v.size = sizeof xyz;
  pcl::PointCloud<pcl::PointXYZ> pts;
  extract_xyz(v, check_layout(v), pts);
  MeshingOptions o;
  o.smooth_px = 0;
  o.max_edge_m = 1.0;
  try {
    mesh_cloud(pts, o);
    ADD_FAILURE() << "a mesh of zero-area triangles was returned";
  } catch (const CloudError& e) {
    EXPECT_NE(std::string(e.what()).find("degenerate"), std::string::npos) << e.what();
  }
}
