// Spherical proxy region (SPR) against a scene mesh, with FCL (paper section 3, Algorithm 1).
//
// A SceneModel is built once per mesh, off the loop (validation, FCL BVH, face normals,
// angle-weighted vertex/edge pseudonormals, crease-aware corner normals for force shading);
// an SprQuery holds every buffer a query needs and answers one query per PSM pose without
// allocating. FCL facts this code relies on (reference.md §5): one contact per touched
// triangle with the triangle index in b1, normal = from the triangle's closest point towards
// the sphere centre, penetration_depth = distance − radius (negative), truncation by tree
// order (reported here as `truncated`), and no contact at all once the centre is deeper than
// r inside — which is why the proxy strategy keeps its own centre outside.
//
// Strategies (all in frame S of the mesh and the tool tip; the result's δx and ẋ are
// Algorithm 1's projections on the normal):
//   paper_average  Algorithm 1 as written: n = normalised sum of the contacts' normals,
//                  depth of the deepest contact — the baseline.
//   paper_plane    section 3.3: a plane grown through the contact points the SPR leaves as
//                  it slides (the last `plane_points`, ≥ `plane_spacing` apart); n is its
//                  normal oriented so n·x_n ≥ 0 (eq. 20). A trail that is still a line only
//                  fixes n ⟂ the contact's velocity (eq. 19): n = the average normal with
//                  the trail direction removed. Fewer than two points: Algorithm 1.
//   nearest        the nearest surface point over the touched triangles; its feature's
//                  angle-weighted pseudonormal tells inside from outside, so the normal is the
//                  continuous direction from that point to the centre.
//   proxy          a god-object sphere (finger proxy) that never enters the surface: each query
//                  sweeps it from where it was towards the tool tip, stopping at the first
//                  touched face, edge or vertex (so edges and vertices are rounded by the
//                  sphere) and sliding on up to three constraint planes. δx = tip − proxy on the
//                  normal, so depth is not limited to r and the tool cannot pop through.
//                  Force shading: on smooth parts of the mesh the normal is interpolated from
//                  the corner normals (faces meeting at less than `crease_deg` share them);
//                  across creases the sphere's rounded normal is used. Optional Coulomb
//                  friction (`friction` = μ): the proxy sticks while the tip stays inside the
//                  friction cone.
#pragma once

#include <Eigen/Core>

#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate::collision {

class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;  ///< m
  std::vector<Eigen::Vector3i> triangles; ///< vertex indices, counter-clockwise seen from outside
  std::vector<int> part;                  ///< scene part of each triangle (empty: all part 0)
};

struct MeshReport {
  size_t degenerate_removed = 0;
};

/// Throws MeshError on an empty mesh, non-finite vertices, out-of-range indices or a `part`
/// list of the wrong length; removes degenerate (zero-area or repeated-index) triangles and
/// reports how many.
MeshReport validate(TriangleMesh& mesh);

enum class Strategy { paper_average, paper_plane, nearest, proxy };
Strategy parse_strategy(const std::string& name);  ///< throws std::invalid_argument naming the choices
const char* to_string(Strategy s);

struct SceneModelImpl;

class SceneModel {
 public:
  /// Validates (throws MeshError) and builds the BVH. crease_deg: faces meeting at a larger
  /// dihedral angle do not share corner normals (force shading stops there).
  explicit SceneModel(TriangleMesh mesh, double crease_deg = 30);
  /// Refit: `previous`'s triangles with moved vertices (a sensed surface that moved but kept
  /// its topology). Reuses the adjacency, refits a copy of the BVH bottom-up instead of
  /// building one; `previous` stays usable. Throws MeshError if the vertex count differs, a
  /// vertex is not finite or a triangle became degenerate (then build a new model).
  SceneModel(const SceneModel& previous, std::vector<Eigen::Vector3d> vertices);
  /// True when `mesh` (before validation) has this model's triangles and vertex count, so
  /// the refit constructor applies.
  bool same_topology(const TriangleMesh& mesh) const;
  ~SceneModel();
  const TriangleMesh& mesh() const;
  const MeshReport& report() const;
  SceneModelImpl& impl() const { return *impl_; }

 private:
  std::unique_ptr<SceneModelImpl> impl_;
};

struct SprOptions {
  double radius = 0.015;                 ///< SPR radius r (m); the paper uses 15 mm
  Strategy strategy = Strategy::proxy;
  size_t max_contacts = 16384;           ///< FCL contacts kept per query (more: truncated)
  bool force_shading = true;             ///< proxy: interpolate corner normals on smooth parts
  double friction = 0;                   ///< proxy: Coulomb μ (0: frictionless)
  int plane_points = 16;                 ///< paper_plane: contact points the plane is grown from
  double plane_spacing = 0.0005;         ///< paper_plane: minimum spacing of stored points (m)
};

struct RawContact {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< FCL's contact position (m)
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();    ///< FCL's normal (triangle → centre)
  double depth = 0;                                    ///< penetration, > 0 when overlapping (m)
  int triangle = -1;
  int part = 0;
};

struct ContactResult {
  bool in_contact = false;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();      ///< unit, out of the surface
  Eigen::Vector3d deflection = Eigen::Vector3d::Zero();  ///< δx on the normal (m)
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();    ///< ẋ on the normal (m/s)
  double depth = 0;                                      ///< |δx| (m)
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();  ///< where the SPR touches (m)
  Eigen::Vector3d proxy = Eigen::Vector3d::Zero();       ///< SPR centre held outside (m)
  size_t contacts = 0;                                   ///< triangles FCL reported
  bool truncated = false;                                ///< the gather hit max_contacts (contacts missing)
};

struct SprQueryImpl;

class SprQuery {
 public:
  /// Allocates everything a query needs (FCL's contact vector is grown here, once).
  SprQuery(const SceneModel& scene, const SprOptions& options);
  SprQuery(const SceneModel& scene, double radius, Strategy strategy, size_t max_contacts = 16384);
  ~SprQuery();
  /// p_SoT_S: SPR centre (tool tip); v_T_S: its velocity. No allocation.
  const ContactResult& query(const Eigen::Vector3d& p_SoT_S, const Eigen::Vector3d& v_T_S);
  /// FCL's raw contacts of the last query (at most max_contacts).
  const std::vector<RawContact>& contacts() const { return contacts_; }
  /// Forget the proxy position and the paper_plane trail.
  void reset();
  /// Take over the history (proxy position, trail) of a query on the previous scene, so a
  /// scene swap does not make the proxy jump. No allocation.
  void continue_from(const SprQuery& previous);
  const SprOptions& options() const { return options_; }
  double radius() const { return options_.radius; }
  Strategy strategy() const { return options_.strategy; }

 private:
  friend struct SprQueryImpl;
  const SceneModel& scene_;
  SprOptions options_;
  std::unique_ptr<SprQueryImpl> impl_;
  ContactResult result_;
  std::vector<RawContact> contacts_;
};

}  // namespace palpate::collision
