#include <palpate/spr_collision.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

using namespace palpate::collision;
using Eigen::Vector3d;

namespace {
/// A square grid in z = 0, edge `step` m, normals +z.
TriangleMesh plane(double half, double step) {
  TriangleMesh m;
  const int n = static_cast<int>(std::round(2 * half / step));
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.vertices.emplace_back(-half + i * step, -half + j * step, 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(a, d, c);
    }
  return m;
}
/// A UV sphere of radius R centred at the origin, outward-facing triangles.
TriangleMesh sphere(double R, int slices, int stacks) {
  TriangleMesh m;
  for (int s = 0; s <= stacks; ++s)
    for (int k = 0; k < slices; ++k) {
      const double th = M_PI * s / stacks, ph = 2 * M_PI * k / slices;
      m.vertices.emplace_back(R * std::sin(th) * std::cos(ph), R * std::sin(th) * std::sin(ph), R * std::cos(th));
    }
  for (int s = 0; s < stacks; ++s)
    for (int k = 0; k < slices; ++k) {
      const int a = s * slices + k, b = s * slices + (k + 1) % slices, c = a + slices, d = b + slices;
      m.triangles.emplace_back(a, c, d);
      m.triangles.emplace_back(a, d, b);
    }
  return m;
}
double angle_deg(const Vector3d& a, const Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}
}  // namespace

TEST(SprCollision, PressedIntoAPlaneNearestIsExactAndTheAverageIsBiased) {
  const SceneModel scene(plane(0.1, 0.005));
  SprQuery q(scene, 0.015, Strategy::nearest);
  const ContactResult& r = q.query(Vector3d(0.0012, -0.0031, 0.010), Vector3d(0.02, 0, -0.05));
  ASSERT_TRUE(r.in_contact);
  EXPECT_NEAR(r.depth, 0.005, 1e-9);
  EXPECT_LT(angle_deg(r.normal, Vector3d::UnitZ()), 1e-6);
  EXPECT_LT((r.deflection - Vector3d(0, 0, 0.005)).norm(), 1e-9);
  EXPECT_LT((r.velocity - Vector3d(0, 0, -0.05)).norm(), 1e-9) << "ẋ is the velocity on the normal";
  EXPECT_GT(r.contacts, 4u);  // one per touched triangle
  EXPECT_FALSE(q.query(Vector3d(0, 0, 0.016), Vector3d::Zero()).in_contact);
  // The paper's average of FCL's per-triangle normals: triangles touched only at an edge or
  // vertex contribute tilted normals, so even a flat plane tilts the force (the depth, from
  // the deepest contact, is right).
  SprQuery paper(scene, 0.015, Strategy::paper_average);
  const ContactResult& a = paper.query(Vector3d(0.0012, -0.0031, 0.010), Vector3d::Zero());
  ASSERT_TRUE(a.in_contact);
  EXPECT_NEAR(a.depth, 0.005, 1e-9);
  const double tilt = angle_deg(a.normal, Vector3d::UnitZ());
  std::printf("paper_average on a 5 mm grid plane: normal tilted %.2f°\n", tilt);
  EXPECT_GT(tilt, 0.1);
  EXPECT_LT(tilt, 20.0);
}

TEST(SprCollision, NearestTellsInsideFromOutsideWhenTheCentreCrossesTheSurface) {
  const SceneModel scene(plane(0.1, 0.005));
  SprQuery q(scene, 0.015, Strategy::nearest);
  const ContactResult& r = q.query(Vector3d(0.001, 0.002, -0.004), Vector3d::Zero());  // centre 4 mm below
  ASSERT_TRUE(r.in_contact);
  EXPECT_NEAR(r.depth, 0.019, 1e-9);
  EXPECT_LT(angle_deg(r.normal, Vector3d::UnitZ()), 1e-6) << "still pushes out of the surface";
}

TEST(SprCollision, OnACurvedMeshNearestFollowsTheAnalyticNormalBetterThanTheAverage) {
  const double R = 0.05, r = 0.015, depth = 0.004;
  const SceneModel scene(sphere(R, 48, 24));  // edges ≈ 6.5 mm
  SprQuery nearest(scene, r, Strategy::nearest), paper(scene, r, Strategy::paper_average);
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  double worst_nearest = 0, worst_paper = 0;
  for (int k = 0; k < 200; ++k) {
    Vector3d dir(g(rng), g(rng), g(rng));
    dir.normalize();
    if (std::abs(dir.z()) > 0.9) continue;  // the poles' fans are a separate story
    const Vector3d c = (R + r - depth) * dir;
    const ContactResult& a = nearest.query(c, Vector3d::Zero());
    ASSERT_TRUE(a.in_contact);
    worst_nearest = std::max(worst_nearest, angle_deg(a.normal, dir));
    const ContactResult& b = paper.query(c, Vector3d::Zero());
    ASSERT_TRUE(b.in_contact);
    worst_paper = std::max(worst_paper, angle_deg(b.normal, dir));
  }
  std::printf("max direction error on a 6.5 mm-faceted sphere: nearest %.2f°, paper_average %.2f°\n", worst_nearest,
              worst_paper);
  EXPECT_LT(worst_nearest, 5.0);
  EXPECT_LE(worst_nearest, worst_paper + 1e-9);
}

TEST(SprCollision, BadMeshesAreErrorsOrRepaired) {
  TriangleMesh empty;
  EXPECT_THROW(SceneModel{empty}, MeshError);
  TriangleMesh m = plane(0.01, 0.01);
  m.vertices[0].x() = NAN;
  EXPECT_THROW(SceneModel{m}, MeshError);
  m = plane(0.01, 0.01);
  m.triangles.emplace_back(0, 1, 99);
  EXPECT_THROW(SceneModel{m}, MeshError);
  m = plane(0.01, 0.01);
  const size_t n = m.triangles.size();
  m.triangles.emplace_back(0, 0, 1);  // repeated index
  m.triangles.emplace_back(0, 1, 2);  // collinear: zero area
  const SceneModel repaired(m);
  EXPECT_EQ(repaired.report().degenerate_removed, 2u);
  EXPECT_EQ(repaired.mesh().triangles.size(), n);
  EXPECT_THROW(parse_strategy("proxyy"), std::invalid_argument);
  SprQuery q(repaired, 0.015, Strategy::nearest);
  EXPECT_FALSE(q.query(Vector3d(NAN, 0, 0), Vector3d::Zero()).in_contact);
}
