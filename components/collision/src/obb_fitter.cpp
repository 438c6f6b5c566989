#include "obb_fitter.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace palpate::collision {

namespace {
// Sets box b (its axes kept) to bound the points.
template <int N>
void fit_extents(fcl::OBBd& b, const Eigen::Vector3d (&points)[N]) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Eigen::Vector3d& v : points) {
    const Eigen::Vector3d l = b.axis.transpose() * v;
    lo = lo.cwiseMin(l);
    hi = hi.cwiseMax(l);
  }
  b.To = b.axis * ((lo + hi) / 2);
  b.extent = (hi - lo) / 2;
}

void refit_obb_node(fcl::BVHModel<fcl::OBBd>& bvh, const geometry::TriangleMesh& m, int id) {
  fcl::BVNode<fcl::OBBd>& node = bvh.getBV(id);
  if (node.isLeaf()) {  // FCL's trees end in one triangle per leaf
    const Eigen::Vector3i& f = m.triangles[node.primitiveId()];
    const Eigen::Vector3d corners[3] = {m.vertices[f(0)], m.vertices[f(1)], m.vertices[f(2)]};
    fit_extents(node.bv, corners);
    return;
  }
  refit_obb_node(bvh, m, node.leftChild());
  refit_obb_node(bvh, m, node.rightChild());
  Eigen::Vector3d corners[16];
  for (int c = 0; c < 2; ++c) {
    const fcl::OBBd& k = bvh.getBV(c == 0 ? node.leftChild() : node.rightChild()).bv;
    for (int i = 0; i < 8; ++i)
      corners[8 * c + i] = k.To + k.axis * Eigen::Vector3d((i & 1 ? 1 : -1) * k.extent(0), (i & 2 ? 1 : -1) * k.extent(1),
                                                            (i & 4 ? 1 : -1) * k.extent(2));
  }
  fit_extents(node.bv, corners);
}

}  // namespace

void refit_obb(fcl::BVHModel<fcl::OBBd>& bvh, const geometry::TriangleMesh& m) { refit_obb_node(bvh, m, 0); }

fcl::OBBd FastObbFitter::fit(unsigned int* primitives, int n) {
  fcl::OBBd b;
  Eigen::Matrix3d axes;
  if (n == 1) {
    const fcl::Triangle& t = triangles_[primitives[0]];
    const Eigen::Vector3d a = vertices_[t[0]], e1 = vertices_[t[1]] - a, e2 = vertices_[t[2]] - a, e3 = e2 - e1;
    Eigen::Vector3d x = e1.squaredNorm() >= e2.squaredNorm() ? e1 : e2;
    if (e3.squaredNorm() > x.squaredNorm()) x = e3;
    const Eigen::Vector3d z = e1.cross(e2);
    if (x.norm() < 1e-15 || z.norm() < 1e-30) {
      axes.setIdentity();
    } else {
      axes.col(0) = x.normalized();
      axes.col(2) = z.normalized();
      axes.col(1) = axes.col(2).cross(axes.col(0));
    }
  } else {
    // The axes from at most ~64 of the node's triangles (evenly spaced in FCL's order); the
    // extents below from all of them, so the box still bounds every triangle.
    const int stride = std::max(1, n / 64);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
    double count = 0;
    for (int i = 0; i < n; i += stride) {
      const fcl::Triangle& t = triangles_[primitives[i]];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d& v = vertices_[t[k]];
        mean += v;
        second.noalias() += v * v.transpose();
        count += 1;
      }
    }
    mean /= count;
    const Eigen::Matrix3d cov = second / count - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);  // eigenvalues ascending
    const Eigen::Vector3d a0 = es.eigenvectors().col(2);
    Eigen::Vector3d a1 = es.eigenvectors().col(1);
    a1 -= a1.dot(a0) * a0;
    if (!a0.allFinite() || a1.norm() < 1e-9) {
      axes.setIdentity();
    } else {
      axes.col(0) = a0.normalized();
      axes.col(1) = a1.normalized();
      axes.col(2) = axes.col(0).cross(axes.col(1));
    }
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (int i = 0; i < n; ++i) {
    const fcl::Triangle& t = triangles_[primitives[i]];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d l = axes.transpose() * vertices_[t[k]];
      lo = lo.cwiseMin(l);
      hi = hi.cwiseMax(l);
    }
  }
  b.axis = axes;
  b.To = axes * ((lo + hi) / 2);
  b.extent = (hi - lo) / 2;
  return b;
}

}  // namespace palpate::collision
