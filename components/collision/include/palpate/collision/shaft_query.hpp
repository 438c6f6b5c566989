// collision::ShaftQuery — contact along the PSM's shaft (issue 12, "the whole instrument"): a
// row of small spheres on the shaft between the wrist and the remote centre of motion, each
// queried against the scene like the tool tip's SPR, their deflections mapped to the tip
// through the lever the shaft makes about the RCM.
//
// Why a row of spheres and not a capsule: the tip's query machinery (FCL sphere vs the BVH,
// one contact per touched triangle, the nearest strategy's pseudonormal telling inside from
// outside) applies to each sphere as it is; FCL's capsule-vs-mesh gives contacts without a
// dependable penetration depth (reference.md §5: distance() returns 0 once penetrating), and
// a force needs the depth. Spheres `spacing` apart with radius ≥ spacing/2 cover the shaft's
// surface to within radius − sqrt(radius² − spacing²/4) of a capsule.
//
// Frames: S is the PSM base frame, whose origin is the RCM (config/psm.urdf: every joint
// solution keeps the shaft through it). W is the wrist (the outer wrist pitch axis, where
// the shaft ends), T the tool tip. Every vector is in S.
//
// The lever (docs/shaft_contact.md has the derivation). A material point K of the shaft at
// distance d from the wrist sits at p_K = (L − d)·u, with p_W = L·u, |u| = 1. Moving the
// wrist by δp_W (the shaft pivots about the RCM and slides along u) moves K by
//     δp_K = J_K δp_W,   J_K = u uᵀ + (r/L)(I − u uᵀ),   r = L − d  (K's distance from the RCM).
// The operator commands the tip's position with the orientation held, so δp_W = δp_T; by
// virtual work a force F_K on the shaft at K is felt at the tip as F_T = J_Kᵀ F_K = J_K F_K:
// its component along the shaft whole (insertion pushes straight back), its lateral part
// scaled by r/L (a contact near the RCM barely resists the tip's motion, one near the wrist
// almost fully). With an isotropic contact stiffness the same holds for deflections, so the
// tip-equivalent deflection Σ J_K δx_K adds to the tip SPR's own, and mtm_control's stiffness
// law and force bound apply to the sum unchanged.
//
// Allocation: everything at construction; query() does not allocate (tested).
#pragma once

#include <palpate/collision/spr_query.hpp>

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace palpate::collision {

struct ShaftOptions {
  int spheres = 0;             ///< 0: no shaft contact (the tip's SPR only)
  double radius = 0.005;       ///< m; the dVRK's instruments are 8.4 mm across
  double spacing = 0.01;       ///< m between sphere centres along the shaft
  double from_wrist = 0.01;    ///< m from the wrist to the first centre (the tip's SPR covers the wrist)
  size_t max_contacts = 4096;  ///< FCL contacts kept per sphere
};

/// One shaft sphere's last query.
struct ShaftSphere {
  bool active = false;                                   ///< inside the patient: between wrist and RCM
  bool in_contact = false;
  double r = 0;                                          ///< its centre's distance from the RCM (m)
  Eigen::Vector3d p_SoK_S = Eigen::Vector3d::Zero();     ///< its centre (m)
  Eigen::Vector3d deflection_S = Eigen::Vector3d::Zero();  ///< at the sphere (m)
  double depth = 0;                                      ///< m
};

struct ShaftResult {
  bool in_contact = false;
  int touching = 0;                                          ///< spheres in contact
  int deepest = -1;                                          ///< index of the deepest, -1 if none
  double depth = 0;                                          ///< the deepest sphere's (m)
  Eigen::Vector3d deflection_at_tip_S = Eigen::Vector3d::Zero();  ///< Σ J_K δx_K (m)
  Eigen::Vector3d velocity_at_tip_S = Eigen::Vector3d::Zero();    ///< Σ J_K ẋ_K, each on its normal (m/s)
};

/// J_K of the header: how the shaft point at distance r_m from the RCM moves with the wrist at
/// p_SoW_S (and, transposed, how a force there is felt at the tip). Identity for r = |p_W|;
/// u uᵀ for r = 0. p_SoW_S must be away from the RCM (|p_W| > 0).
Eigen::Matrix3d shaft_lever(const Eigen::Vector3d& p_SoW_S, double r_m);

class ShaftQuery {
 public:
  /// Throws std::invalid_argument naming the option out of range.
  ShaftQuery(const SceneModel& scene, const ShaftOptions& options);
  ~ShaftQuery();
  /// p_SoW_S: the wrist; v_T_S: the tool tip's velocity (taken as the wrist's, orientation
  /// held). Spheres past the RCM (r ≤ 0) are inactive. No allocation.
  const ShaftResult& query(const Eigen::Vector3d& p_SoW_S, const Eigen::Vector3d& v_T_S);
  const std::vector<ShaftSphere>& spheres() const { return spheres_; }
  const ShaftOptions& options() const { return options_; }

 private:
  ShaftOptions options_;
  std::vector<std::unique_ptr<SprQuery>> queries_;
  std::vector<ShaftSphere> spheres_;
  ShaftResult result_;
};

}  // namespace palpate::collision
