// Meshed surfaces the tests and benchmarks build scenes from (collision, the depth camera,
// the contact benchmark): one generator per shape, header-only.
#pragma once

#include <palpate/geometry/triangle_mesh.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace palpate::geometry::fixtures {

/// Quad grid (ni × nj cells) of vertex(i, j), split into (a, b, d) and (a, d, c) with
/// a = (i, j), b = (i+1, j), c = (i, j+1), d = (i+1, j+1): counter-clockwise seen from the
/// side ∂/∂i × ∂/∂j points to. wrap_i/wrap_j: the grid is periodic in that direction.
template <class Vertex>
TriangleMesh grid_mesh(int ni, int nj, bool wrap_i, bool wrap_j, Vertex vertex) {
  TriangleMesh m;
  const int vi = wrap_i ? ni : ni + 1, vj = wrap_j ? nj : nj + 1;
  m.vertices.reserve(static_cast<size_t>(vi) * vj);
  for (int j = 0; j < vj; ++j)
    for (int i = 0; i < vi; ++i) m.vertices.push_back(vertex(i, j));
  const auto index = [&](int i, int j) { return (j % vj) * vi + (i % vi); };
  m.triangles.reserve(2 * static_cast<size_t>(ni) * nj);
  for (int j = 0; j < nj; ++j)
    for (int i = 0; i < ni; ++i) {
      const int a = index(i, j), b = index(i + 1, j), c = index(i, j + 1), d = index(i + 1, j + 1);
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(a, d, c);
    }
  return m;
}

/// A square grid of half-width `half` (m) and edge `step` (m) in z = 0, normals +z, tilted
/// by `tilt_rad` about x.
inline TriangleMesh plane(double half, double step, double tilt_rad = 0) {
  const int n = static_cast<int>(std::round(2 * half / step));
  const Eigen::Matrix3d R_WP = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return grid_mesh(n, n, false, false,
                   [&](int i, int j) { return Eigen::Vector3d(R_WP * Eigen::Vector3d(-half + i * step, -half + j * step, 0)); });
}

/// A UV sphere of radius R at the origin with one vertex per pole (a proper manifold: the
/// pole fans are shaded like the rest), slices/2 stacks, outward triangles.
inline TriangleMesh uv_sphere(double R, int slices) {
  const int stacks = std::max(2, slices / 2);
  TriangleMesh m;
  m.vertices.emplace_back(0, 0, R);
  for (int s = 1; s < stacks; ++s)
    for (int k = 0; k < slices; ++k) {
      const double th = M_PI * s / stacks, ph = 2 * M_PI * k / slices;
      m.vertices.emplace_back(R * std::sin(th) * std::cos(ph), R * std::sin(th) * std::sin(ph), R * std::cos(th));
    }
  m.vertices.emplace_back(0, 0, -R);
  const int north = 0, south = static_cast<int>(m.vertices.size()) - 1;
  const auto ring = [&](int s, int k) { return 1 + (s - 1) * slices + (k % slices); };
  for (int k = 0; k < slices; ++k) m.triangles.emplace_back(north, ring(1, k), ring(1, k + 1));
  for (int s = 1; s < stacks - 1; ++s)
    for (int k = 0; k < slices; ++k) {
      const int a = ring(s, k), b = ring(s, k + 1), c = ring(s + 1, k), d = ring(s + 1, k + 1);
      m.triangles.emplace_back(a, c, d);
      m.triangles.emplace_back(a, d, b);
    }
  for (int k = 0; k < slices; ++k) m.triangles.emplace_back(ring(stacks - 1, k), south, ring(stacks - 1, k + 1));
  return m;
}

/// A UV sphere whose poles are rings of coincident vertices (the pole triangles are
/// degenerate: validation removes them, and the poles stay open seams).
inline TriangleMesh uv_sphere_open_poles(double R, int slices, int stacks) {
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

/// An axis-aligned cube of half-size h centred at c, outward triangles (sharp 90° edges).
inline TriangleMesh cube(double h, const Eigen::Vector3d& c = Eigen::Vector3d::Zero()) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back(c + h * Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1));
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

}  // namespace palpate::geometry::fixtures
