// The triangle geometry under the contact queries, against values worked out by hand on the
// unit right triangle a = 0, b = x̂, c = ŷ.
#include <palpate/collision/triangle_geometry.hpp>

#include <gtest/gtest.h>

using namespace palpate::collision;
using Eigen::Vector3d;

namespace {
const Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);

void expect_closest(const Vector3d& p, const Vector3d& expected, int expected_feature) {
  int feature = -1;
  const Vector3d q = closest_point_on_triangle(p, a, b, c, feature);
  EXPECT_LT((q - expected).norm(), 1e-15) << "from " << p.transpose() << ": " << q.transpose();
  EXPECT_EQ(feature, expected_feature) << "from " << p.transpose();
}
}  // namespace

TEST(TriangleGeometry, TheClosestPointAndItsFeatureInEveryRegion) {
  expect_closest({0.2, 0.3, 5}, {0.2, 0.3, 0}, 6);     // above the face: straight down
  expect_closest({0.2, 0.3, -2}, {0.2, 0.3, 0}, 6);    // below it too
  expect_closest({-1, -1, 2}, a, 0);                   // behind both edges at a
  expect_closest({2, -0.5, 0}, b, 1);
  expect_closest({-0.5, 2, 1}, c, 2);
  expect_closest({0.5, -2, 0}, {0.5, 0, 0}, 3);        // off edge ab
  expect_closest({1, 1, 0}, {0.5, 0.5, 0}, 4);         // off edge bc (the hypotenuse)
  expect_closest({-3, 0.4, 0.7}, {0, 0.4, 0}, 5);      // off edge ca
}

TEST(TriangleGeometry, BarycentricCoordinatesReproduceThePoint) {
  const Vector3d w = barycentric({0.2, 0.3, 0}, a, b, c);
  EXPECT_LT((w - Vector3d(0.5, 0.2, 0.3)).norm(), 1e-15);
  const Vector3d centroid = barycentric((a + b + c) / 3, a, b, c);
  EXPECT_LT((centroid - Vector3d::Constant(1.0 / 3)).norm(), 1e-15);
  EXPECT_LT(barycentric({1, 1, 0}, a, b, c).minCoeff(), 0) << "outside: a negative weight (here a's: 1 − 1 − 1)";
  EXPECT_NEAR(barycentric({1, 1, 0}, a, b, c)(0), -1, 1e-15);
}

TEST(TriangleGeometry, SphereEntryTimeOfASweepTowardsAPoint) {
  // A sphere of radius 1 from (0, 0, 5) moving by (0, 0, −10) towards the origin:
  // |m + t d|² − r² = 100 t² − 100 t + 24, first root t = 0.4 (centre at z = 1).
  EXPECT_NEAR(sphere_entry_time(100, -100, 24), 0.4, 1e-15);
  EXPECT_EQ(sphere_entry_time(100, -100, -1), 0.0) << "already overlapping and moving in: now";
  EXPECT_GT(sphere_entry_time(100, 100, -1), 1.0) << "overlapping but moving out: never enters";
  EXPECT_GT(sphere_entry_time(100, 100, 24), 1.0) << "moving away: the roots are behind";
  EXPECT_GT(sphere_entry_time(1, 0, 1), 1.0) << "passing by: no real root";
  EXPECT_GT(sphere_entry_time(0, -1, 1), 1.0) << "not moving";
  EXPECT_NEAR(sphere_entry_time(1, -4, 3), 1.0, 1e-15) << "touching exactly at the end of the sweep";
}
