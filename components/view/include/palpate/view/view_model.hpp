// The live view's picture of the loop, without DDS: the newest contact, haptic wrench, arm
// poses, component statuses and scene, turned into what viewers draw —
//   - visualization_msgs MarkerArray (Foxglove, rviz2): the scene meshes as TRIANGLE_LIST in
//     their frames; the tool tip T, the SPR sphere, the proxy P, the contact normal n_S and the
//     force arrow (length ∝ |F|, the paper's overlay, section 5), all in the scene frame S;
//   - tf2_msgs TFMessage for /tf: world → S (identity), S → T, world → M (an offset, so the
//     two arms are not drawn on top of each other), M → H;
//   - JSON for palpate's browser page (state at the view's rate, scene when it changes).
//
// Frames: S = PSM base (the scene and contact frame, "PSM1_base"), T = PSM tool tip, M = MTM
// base ("MTMR_base"), H = MTM handle. The haptic wrench is the force on the hand, in M; the
// arrow shows it in S: F_S = R_SM · F_M, with the teleop's registration R_SM.
//
// Inputs with non-finite values are refused (the setter returns false) and leave the model
// as it was. Not thread-safe: the owner serialises calls.
#pragma once

#include <palpate/msgs.hpp>

#include <Eigen/Geometry>

#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace palpate::view {

using ContactState = palpate_msgs::msg::dds_::ContactState_;
using ComponentStatus = palpate_msgs::msg::dds_::ComponentStatus_;
using Scene = palpate_msgs::msg::dds_::Scene_;
using WrenchStamped = geometry_msgs::msg::dds_::WrenchStamped_;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
using MarkerArray = visualization_msgs::msg::dds_::MarkerArray_;
using TFMessage = tf2_msgs::msg::dds_::TFMessage_;

struct ViewSettings {
  std::string world_frame = "world";
  std::string psm = "PSM1";  ///< S = "<psm>_base", T = "<psm>_tip"
  std::string mtm = "MTMR";  ///< M = "<mtm>_base", H = "<mtm>_handle"
  Eigen::Matrix3d R_SM = Eigen::Matrix3d::Identity();  ///< MTM base in PSM base (teleop's)
  Eigen::Vector3d p_WoM_W{0, 0.3, 0};  ///< where M is drawn in the world (m)
  double force_scale_m_per_N = 0.01;   ///< force arrow length per newton
  /// mtm_control's instance name: its status latency is the loop latency on the page.
  std::string controller = "mtm_control";
};

/// Marker ids in namespace "contact" (stable, so viewers replace rather than add).
enum ContactMarkerId : int32_t { kTip = 0, kSpr = 1, kProxy = 2, kNormal = 3, kForce = 4 };

class ViewModel {
 public:
  explicit ViewModel(ViewSettings settings);

  bool set_contact(const ContactState& contact);
  bool set_haptic_wrench(const WrenchStamped& wrench);
  bool set_psm_pose(const PoseStamped& X_ST);
  bool set_mtm_pose(const PoseStamped& X_MH);
  void set_status(const ComponentStatus& status);
  /// False for a scene with a non-finite vertex or an index past its vertices.
  bool set_scene(const Scene& scene);

  bool has_contact() const { return contact_.has_value(); }
  uint32_t scene_revision() const { return scene_revision_; }
  bool has_scene() const { return has_scene_; }
  /// F_S (N): the newest haptic force shown in S; zero before the first wrench.
  Eigen::Vector3d force_S() const { return settings_.R_SM * f_M_; }

  /// Tip, SPR, proxy, normal and force arrow in S. Empty before the first contact.
  void contact_markers(int64_t stamp_ns, MarkerArray& out) const;
  /// DELETEALL in namespace "scene", then one TRIANGLE_LIST per mesh.
  void scene_markers(int64_t stamp_ns, MarkerArray& out) const;
  /// The frames known so far (world → S always).
  void transforms(int64_t stamp_ns, TFMessage& out) const;

  /// {"t_ns", "contact": {...} | null, "force_S", "force_N", "latency_s", "scene_revision",
  ///  "statuses": [...]} for the page.
  std::string state_json(int64_t stamp_ns) const;
  /// {"revision", "frame", "meshes": [{"id", "position", "orientation" (x,y,z,w),
  ///  "vertices" (flat, m), "triangles" (flat indices)}]}.
  std::string scene_json() const;

 private:
  ViewSettings settings_;
  std::optional<ContactState> contact_;
  Eigen::Vector3d f_M_ = Eigen::Vector3d::Zero();
  std::optional<Eigen::Isometry3d> X_ST_, X_MH_;
  std::map<std::string, ComponentStatus> statuses_;
  Scene scene_;
  bool has_scene_ = false;
  uint32_t scene_revision_ = 0;
};

}  // namespace palpate::view
