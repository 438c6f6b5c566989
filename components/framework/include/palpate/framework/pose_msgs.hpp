// geometry_msgs Pose / Point / Vector3 and shape_msgs Mesh ↔ Eigen, in one place. The
// point and pose ones are allocation-free (safe on the loop path); the mesh ones allocate.
#pragma once

#include <palpate/msgs.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace palpate {

/// Writes x, y, z of a geometry_msgs Point_ or Vector3_.
template <class XYZ>
inline void set_xyz(XYZ& out, const Eigen::Vector3d& v) {
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
}

template <class XYZ>
inline Eigen::Vector3d get_xyz(const XYZ& in) {
  return {in.x(), in.y(), in.z()};
}

inline void to_msg(const Eigen::Isometry3d& X, geometry_msgs::msg::dds_::Pose_& out) {
  const Eigen::Quaterniond q(X.linear());
  set_xyz(out.position(), X.translation());
  out.orientation().x(q.x());
  out.orientation().y(q.y());
  out.orientation().z(q.z());
  out.orientation().w(q.w());
}

/// False (X untouched) for a non-finite position or an orientation that is not a unit
/// quaternion within 1e-3 — a malformed pose never becomes a transform.
inline bool from_msg(const geometry_msgs::msg::dds_::Pose_& in, Eigen::Isometry3d& X) {
  const auto& o = in.orientation();
  const Eigen::Quaterniond q(o.w(), o.x(), o.y(), o.z());
  const Eigen::Vector3d p = get_xyz(in.position());
  if (!p.allFinite() || !q.coeffs().allFinite() || std::abs(q.norm() - 1) > 1e-3) return false;
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = p;
  return true;
}

/// Vertices (m) and triangles (vertex indices) into a shape_msgs Mesh_.
inline void to_msg(const std::vector<Eigen::Vector3d>& vertices, const std::vector<Eigen::Vector3i>& triangles,
                   shape_msgs::msg::dds_::Mesh_& out) {
  out.vertices().resize(vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) set_xyz(out.vertices()[i], vertices[i]);
  out.triangles().resize(triangles.size());
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Eigen::Vector3i& f = triangles[i];
    out.triangles()[i].vertex_indices(
        {static_cast<uint32_t>(f(0)), static_cast<uint32_t>(f(1)), static_cast<uint32_t>(f(2))});
  }
}

/// The other way. Indices are taken as they are: validate the mesh before use (an index
/// past INT_MAX becomes negative, which validation rejects like any out-of-range one).
inline void from_msg(const shape_msgs::msg::dds_::Mesh_& in, std::vector<Eigen::Vector3d>& vertices,
                     std::vector<Eigen::Vector3i>& triangles) {
  vertices.clear();
  vertices.reserve(in.vertices().size());
  for (const auto& v : in.vertices()) vertices.push_back(get_xyz(v));
  triangles.clear();
  triangles.reserve(in.triangles().size());
  for (const auto& t : in.triangles()) {
    const auto& i = t.vertex_indices();
    triangles.emplace_back(static_cast<int>(i[0]), static_cast<int>(i[1]), static_cast<int>(i[2]));
  }
}

}  // namespace palpate
