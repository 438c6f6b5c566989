// Meshes the tests of collision and of the sensors that see it build scenes from.
#pragma once

#include <palpate/spr_collision.hpp>

#include <Eigen/Geometry>

#include <cmath>

namespace palpate::collision::test {

/// A square grid of half-width `half` (m) and edge `step` (m) in z = 0, normals +z, tilted
/// by `tilt_rad` about x.
inline TriangleMesh plane(double half, double step, double tilt_rad = 0) {
  TriangleMesh m;
  const int n = static_cast<int>(std::round(2 * half / step));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.vertices.push_back(R * Eigen::Vector3d(-half + i * step, -half + j * step, 0));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(a, d, c);
    }
  return m;
}

}  // namespace palpate::collision::test
