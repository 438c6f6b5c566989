// Bounding boxes for FCL's OBB tree: a fitter cheaper than FCL's, and a bottom-up refit.
#pragma once

#include <palpate/geometry/triangle_mesh.hpp>

#include <fcl/fcl.h>

namespace palpate::collision {

// FCL's OBB fitter, with the same boxes but cheaper: FCL diagonalises each node's covariance
// by Jacobi iterations over all its vertices, then projects them; here the covariance of a
// sample of the node's triangles, a closed-form 3 × 3 eigen-solve, and for a leaf its
// triangle's own frame (normal, longest edge). Axis 0 stays the direction of largest spread,
// which FCL's splitter cuts across, so the trees keep FCL's shape.
class FastObbFitter : public fcl::detail::BVFitterBase<fcl::OBBd> {
 public:
  void set(fcl::Vector3d* v, fcl::Triangle* t, fcl::BVHModelType) override { vertices_ = v, triangles_ = t; }
  void set(fcl::Vector3d* v, fcl::Vector3d*, fcl::Triangle* t, fcl::BVHModelType) override { vertices_ = v, triangles_ = t; }
  void clear() override { vertices_ = nullptr, triangles_ = nullptr; }
  fcl::OBBd fit(unsigned int* primitives, int n) override;

 private:
  fcl::Vector3d* vertices_ = nullptr;
  fcl::Triangle* triangles_ = nullptr;
};

/// New extents for every node of `bvh` (its axes kept) around `mesh`'s moved vertices: a leaf
/// from its triangle, an inner node from its children's corners — conservative, so every
/// query stays exact. Not FCL's own refit: for OBBs it fits and merges every node with an
/// eigen-decomposition, slower than a new build.
void refit_obb(fcl::BVHModel<fcl::OBBd>& bvh, const geometry::TriangleMesh& mesh);

}  // namespace palpate::collision
