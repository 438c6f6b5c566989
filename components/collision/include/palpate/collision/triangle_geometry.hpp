// Triangle geometry the contact queries are made of: the closest point and its feature,
// barycentric coordinates, and when a moving sphere first touches a quadric. Inline: they
// run per candidate triangle on the loop, in the query's inner loops.
#pragma once

#include <Eigen/Core>

#include <cmath>

namespace palpate::collision {

/// Closest point on triangle (a, b, c) to p, and the feature that holds it: vertex k as k
/// (0..2), edge (k, k+1) as 3 + k, the face as 6 (Ericson, Real-Time Collision Detection 5.1.5).
inline Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                 const Eigen::Vector3d& b, const Eigen::Vector3d& c, int& feature) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return feature = 0, a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return feature = 1, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return feature = 3, a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return feature = 2, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return feature = 5, a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return feature = 4, b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1 / (va + vb + vc);
  return feature = 6, a + ab * (vb * denom) + ac * (vc * denom);
}

/// Barycentric coordinates (weights of a, b, c) of q, a point in the triangle's plane.
inline Eigen::Vector3d barycentric(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& c) {
  const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = q - a;
  const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
  const double den = d00 * d11 - d01 * d01;
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return {1 - v - w, v, w};
}

/// For a sphere swept along t ∈ [0, 1] whose distance condition to a feature is the quadric
/// a t² + b t + c ≤ 0 (c > 0: apart at t = 0): the first t it touches. 0 when it already
/// overlaps (c ≤ 0) and moves further in (b < 0); a value > 1 when it never touches.
inline double sphere_entry_time(double a, double b, double c) {
  if (c <= 0) return b < 0 ? 0.0 : 2.0;
  if (a < 1e-30) return 2.0;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return 2.0;
  const double t = (-b - std::sqrt(disc)) / (2 * a);
  return t >= 0 ? t : 2.0;
}

}  // namespace palpate::collision
