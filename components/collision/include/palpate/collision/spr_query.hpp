// collision::SprQuery — the spherical proxy region (SPR) of radius r at the tool tip against
// a SceneModel, one query per PSM pose (paper section 3, Algorithm 1).
//
// Frames: S is the scene frame (the PSM base) in which the model's vertices, the tool tip T
// and every result are expressed. In a result, P is the SPR centre held outside the surface
// (the proxy) and C the point where the SPR touches the surface.
//
// An SprQuery holds every buffer a query needs: after construction query() does not allocate
// (tested). FCL facts this code relies on: one contact per touched triangle with the
// triangle index in b1, normal = from the triangle's closest point towards the sphere
// centre, penetration_depth = distance − radius (negative), truncation by tree order
// (reported as `truncated`), and no contact at all once the centre is deeper than r inside —
// which is why the proxy strategy keeps its own centre outside.
//
// Strategies (chosen once, at construction; the result's δx and ẋ are Algorithm 1's
// projections on the normal):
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
//                  sphere) and sliding on up to three constraint planes. δx = proxy − tip on the
//                  normal, so depth is not limited to r and the tool cannot pop through.
//                  Force shading: on smooth parts of the mesh the normal is interpolated from
//                  the corner normals (faces meeting at less than `crease_deg` share them);
//                  across creases the sphere's rounded normal is used. Optional Coulomb
//                  friction (`friction` = μ): the proxy sticks while the tip stays inside the
//                  friction cone.
#pragma once

#include <palpate/collision/scene_model.hpp>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace palpate::collision {

enum class Strategy { paper_average, paper_plane, nearest, proxy };
Strategy parse_strategy(const std::string& name);  ///< throws std::invalid_argument naming the choices
const char* to_string(Strategy s);

struct SprOptions {
  double radius = 0.015;                 ///< SPR radius r (m); the paper uses 15 mm
  Strategy strategy = Strategy::proxy;
  size_t max_contacts = 16384;           ///< FCL contacts kept per query (more: truncated)
  bool force_shading = true;             ///< proxy: interpolate corner normals on smooth parts
  double friction = 0;                   ///< proxy: Coulomb μ (0: frictionless)
  int plane_points = 16;                 ///< paper_plane: contact points the plane is grown from
  double plane_spacing = 0.0005;         ///< paper_plane: minimum spacing of stored points (m)
};

/// One touched triangle.
struct RawContact {
  Eigen::Vector3d p_SoC_S = Eigen::Vector3d::Zero();  ///< contact point C (m)
  Eigen::Vector3d n_S = Eigen::Vector3d::Zero();      ///< unit, from the triangle towards the SPR centre
  double depth = 0;                                   ///< penetration, > 0 when overlapping (m)
  int triangle = -1;
  int part = 0;
};

struct ContactResult {
  bool in_contact = false;
  Eigen::Vector3d n_S = Eigen::Vector3d::Zero();           ///< unit, out of the surface
  Eigen::Vector3d deflection_S = Eigen::Vector3d::Zero();  ///< δx: depth · n_S, plus the proxy's friction lag (m)
  Eigen::Vector3d velocity_S = Eigen::Vector3d::Zero();    ///< ẋ: the tip's velocity on n_S (m/s)
  double depth = 0;                                        ///< |δx on n_S| (m)
  Eigen::Vector3d p_SoC_S = Eigen::Vector3d::Zero();       ///< where the SPR touches (m)
  Eigen::Vector3d p_SoP_S = Eigen::Vector3d::Zero();       ///< SPR centre held outside: the proxy (m)
  size_t contacts = 0;                                     ///< triangles touched
  bool truncated = false;                                  ///< the gather hit max_contacts (contacts missing)
};

class ContactStrategy;
struct QueryData;

class SprQuery {
 public:
  /// Allocates everything a query needs (FCL's contact vector is grown here, once). Throws
  /// std::invalid_argument on options out of range.
  SprQuery(const SceneModel& scene, const SprOptions& options);
  SprQuery(const SceneModel& scene, double radius, Strategy strategy, size_t max_contacts = 16384);
  ~SprQuery();
  /// p_SoT_S: SPR centre (tool tip); v_T_S: its velocity. No allocation.
  const ContactResult& query(const Eigen::Vector3d& p_SoT_S, const Eigen::Vector3d& v_T_S);
  /// The touched triangles of the last query (at most max_contacts).
  const std::vector<RawContact>& contacts() const;
  /// Forget the proxy position and the paper_plane trail.
  void reset();
  /// Take over the history (proxy position, trail) of a query on the previous scene, so a
  /// scene swap does not make the proxy jump. No allocation.
  void continue_from(const SprQuery& previous);
  const SprOptions& options() const { return options_; }
  double radius() const { return options_.radius; }
  Strategy strategy() const { return options_.strategy; }

 private:
  SprOptions options_;
  std::unique_ptr<QueryData> data_;
  std::unique_ptr<ContactStrategy> strategy_;
  ContactResult result_;
};

}  // namespace palpate::collision
