// geometry_msgs Pose / Point / Vector3 ↔ Eigen, in one place. Allocation-free: safe on the
// loop path.
#pragma once

#include <palpate/msgs.hpp>

#include <Eigen/Geometry>

#include <cmath>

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

}  // namespace palpate
