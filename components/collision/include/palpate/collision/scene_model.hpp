// collision::SceneModel — a scene mesh made ready for contact queries, built once per mesh
// off the loop: validation, FCL's OBB tree, face normals, angle-weighted vertex and edge
// pseudonormals (inside or outside), crease-aware corner normals (force shading). Constant
// once built: any number of SprQuery objects, on any threads, may query one model.
#pragma once

#include <palpate/geometry/triangle_mesh.hpp>

#include <memory>
#include <vector>

namespace palpate::collision {

// Collision works on the geometry library's meshes.
using geometry::MeshError;
using geometry::MeshReport;
using geometry::TriangleMesh;
using geometry::validate;

struct SceneModelImpl;

class SceneModel {
 public:
  /// Validates (throws geometry::MeshError) and builds the BVH. crease_deg: faces meeting at
  /// a larger dihedral angle do not share corner normals (force shading stops there).
  explicit SceneModel(geometry::TriangleMesh mesh, double crease_deg = 30);
  /// Refit: `previous`'s triangles with moved vertices (a sensed surface that moved but kept
  /// its topology). Reuses the adjacency, refits a copy of the BVH bottom-up instead of
  /// building one; `previous` stays usable. Throws MeshError if the vertex count differs, a
  /// vertex is not finite or a triangle became degenerate (then build a new model).
  SceneModel(const SceneModel& previous, std::vector<Eigen::Vector3d> vertices);
  /// True when `mesh` (before validation) has this model's triangles and vertex count, so
  /// the refit constructor applies.
  bool same_topology(const geometry::TriangleMesh& mesh) const;
  ~SceneModel();
  const geometry::TriangleMesh& mesh() const;
  const geometry::MeshReport& report() const;
  const SceneModelImpl& impl() const { return *impl_; }

 private:
  std::unique_ptr<SceneModelImpl> impl_;
};

}  // namespace palpate::collision
