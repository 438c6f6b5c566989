// The simulated depth camera: geometry (pinhole, depths), the noise model, and the whole
// sensing path — a mesh built by perception from the camera's cloud of the default scene
// lies within a stated distance of the scene mesh (Hausdorff, both ways over the visible
// region).
#include <palpate/base/data_path.hpp>
#include <palpate/collision/spr_query.hpp>
#include <palpate/sensors/depth_camera.hpp>
#include <palpate/geometry/scene_io.hpp>
#include <palpate/geometry/test_surfaces.hpp>
#include <palpate/perception/point_cloud.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace palpate;
using Eigen::Vector3d;

namespace {
using palpate::geometry::fixtures::plane;
Eigen::Isometry3d looking_down(double height) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Vector3d(0, 0, height);
  X.linear() = Eigen::AngleAxisd(M_PI, Vector3d::UnitX()).toRotationMatrix();
  return X;
}
pcl::PointCloud<pcl::PointXYZ> to_pcl(const std::vector<float>& xyz, int w, int h) {
  pcl::PointCloud<pcl::PointXYZ> c;
  c.resize(static_cast<size_t>(w) * h);
  c.width = w;
  c.height = h;
  c.is_dense = false;
  for (size_t i = 0; i < c.size(); ++i) c.points[i] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return c;
}
/// Distance from p to the scene mesh (up to 10 mm; beyond: 10 mm).
double distance_to(collision::SprQuery& q, const Vector3d& p) {
  const collision::ContactResult& r = q.query(p, Vector3d::Zero());
  if (!r.in_contact) return q.radius();
  return std::abs(q.radius() - r.depth);
}
}  // namespace

TEST(DepthCamera, PinholeGeometryAndDepth) {
  sensors::CameraModel m;
  m.noise = false;
  sensors::DepthCamera cam(plane(1.0, 0.1), m);
  std::vector<float> xyz;
  const size_t valid = cam.render(looking_down(0.5), xyz);
  EXPECT_EQ(valid, 640u * 480u) << "a 2 m plane at 0.5 m fills the image";
  for (size_t i = 0; i < valid; i += 997) EXPECT_NEAR(xyz[3 * i + 2], 0.5f, 1e-5);
  // Pixel (u, v) sees x = (u − cx)/fx · z, y = (v − cy)/fy · z.
  const int u = 600, v = 40;
  const float* p = &xyz[3 * (v * 640 + u)];
  EXPECT_NEAR(p[0], (u - 319.5) / 525 * 0.5, 1e-5);
  EXPECT_NEAR(p[1], (v - 239.5) / 525 * 0.5, 1e-5);
  // Out of range: nothing.
  EXPECT_EQ(cam.render(looking_down(2.5), xyz), 0u);
  EXPECT_TRUE(std::isnan(xyz[0]));
  EXPECT_THROW(sensors::DepthCamera(geometry::TriangleMesh{}, m), std::runtime_error);
}

TEST(DepthCamera, NoiseGrowsWithDepthAndGrazingSurfacesDropOut) {
  sensors::CameraModel m;
  m.dropout = 0;
  const auto spread = [&](double depth) {
    sensors::DepthCamera cam(plane(2.0, 0.2), m, 7);
    std::vector<float> xyz;
    cam.render(looking_down(depth), xyz);
    double s = 0, s2 = 0;
    int n = 0;
    for (size_t i = 0; i < xyz.size(); i += 3)
      if (std::isfinite(xyz[i + 2])) s += xyz[i + 2] - depth, s2 += (xyz[i + 2] - depth) * (xyz[i + 2] - depth), ++n;
    return std::sqrt(s2 / n - (s / n) * (s / n));
  };
  const double near = spread(0.3), far = spread(1.0);
  std::printf("depth noise: σ %.3f mm at 0.3 m, %.3f mm at 1.0 m\n", near * 1e3, far * 1e3);
  EXPECT_NEAR(near, m.sigma0_m + m.sigma2_per_m * 0.09, 0.1 * near);
  EXPECT_NEAR(far, m.sigma0_m + m.sigma2_per_m * 1.0, 0.1 * far);
  // A plane seen at 85° from its normal returns (almost) nothing; at 30° everything (a narrow
  // field of view, so every ray meets the plane at about the same angle).
  m.fx = m.fy = 5000;
  std::vector<float> xyz;
  sensors::DepthCamera grazing(plane(2.0, 0.2, 85 * M_PI / 180), m);
  sensors::DepthCamera oblique(plane(2.0, 0.2, 30 * M_PI / 180), m);
  const size_t g = grazing.render(looking_down(0.5), xyz), o = oblique.render(looking_down(0.5), xyz);
  EXPECT_GT(o, 640u * 480u * 9 / 10);
  EXPECT_LT(g, o / 10);
}

TEST(DepthCamera, SensedMeshOfTheDefaultSceneIsWithinAMillimetreOfIt) {
  const std::string root = palpate::data_dir();
  const auto parts = geometry::load_scene_file(root + "/config/scenes/default.yaml", root);
  const geometry::TriangleMesh scene = geometry::merge(parts);
  const collision::SceneModel model(scene);
  collision::SprQuery dist(model, 0.010, collision::Strategy::nearest);
  sensors::CameraModel m;  // 160 × 120 with the same field of view as 640 × 480 at f = 525
  m.width = 160, m.height = 120, m.fx = m.fy = 131.25, m.cx = 79.5, m.cy = 59.5;
  Eigen::Isometry3d X_SC = looking_down(-0.02);  // 112 mm above the organ's top
  for (bool noise : {false, true}) {
    m.noise = noise;
    sensors::DepthCamera cam(scene, m, 3);
    std::vector<float> xyz;
    cam.render(X_SC, xyz);
    // Noise off: no smoothing, so the check is the camera's and the mesher's geometry alone.
    // Noise on: perception's default depth smoothing, as in the sensed closed loop.
    perception::MeshingOptions mo;
    if (!noise) mo.smooth_px = 0;
    const geometry::TriangleMesh sensed_C = perception::mesh_cloud(to_pcl(xyz, m.width, m.height), mo);
    std::vector<Vector3d> sensed;
    for (const auto& v : sensed_C.vertices) sensed.push_back(X_SC * v);
    // Sensed → scene: every vertex, and every triangle's centroid (the surface in between).
    std::vector<double> dv, dc;
    for (const auto& v : sensed) dv.push_back(distance_to(dist, v));
    for (const auto& f : sensed_C.triangles) dc.push_back(distance_to(dist, (sensed[f(0)] + sensed[f(1)] + sensed[f(2)]) / 3));
    std::sort(dv.begin(), dv.end());
    std::sort(dc.begin(), dc.end());
    // Scene → sensed over the visible region: organ vertices on its upper cap, away from the
    // rib (which hides part of it) and from the image border.
    double worst_cover = 0;
    int covered = 0, cap = 0;
    for (size_t i = 0; i < parts[0].mesh.vertices.size(); ++i) {
      const Vector3d& s = scene.vertices[i];
      if (s.z() < -0.137 || std::abs(s.y() - 0.022) < 0.012) continue;
      ++cap;
      double best = 1;
      for (const auto& v : sensed) best = std::min(best, (v - s).norm());
      worst_cover = std::max(worst_cover, best);
      covered += best < 0.002;
    }
    std::printf("noise %s: sensed→scene vertices median %.3f max %.3f mm, centroids max %.3f mm; scene→sensed max %.3f mm over %d cap vertices\n",
                noise ? "on " : "off", dv[dv.size() / 2] * 1e3, dv.back() * 1e3, dc.back() * 1e3, worst_cover * 1e3, cap);
    ASSERT_GT(cap, 50);
    EXPECT_EQ(covered, cap);
    if (!noise) {
      EXPECT_LT(dv.back(), 0.00005) << "noise-free returns lie on the scene";
      EXPECT_LT(dc.back(), 0.001) << "chords between neighbouring pixels stay within 1 mm";
      EXPECT_LT(worst_cover, 0.0015);
    } else {
      EXPECT_LT(dv[dv.size() / 2], 0.0003);
      EXPECT_LT(dv[dv.size() * 99 / 100], 0.0012);
    }
  }
}
