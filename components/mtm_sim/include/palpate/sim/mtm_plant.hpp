// MtmPlant: the simulated MTM — rigid-body dynamics of the 7-joint arm plus what a real one
// adds — integrated with fixed-step RK4. Constant parameters, preallocated state; step()
// does not allocate.
//
//   (M(q) + I_a) q̈ + C(q, q̇) q̇ + G(q) = τ_motor + J_vᵀ(q) F_H_M − τ_friction(q̇) − τ_unmodeled(q) − τ_stop(q, q̇)
//
//   I_a           the motors' armature: diag(J_rotor,i · N_i²), each rotor's inertia reflected
//                 through its gear/capstan ratio, as dVRK dynamic identifications add it to the
//                 joint-space inertia (Wang et al. 2019; their dvrk_dynamics_identification
//                 package carries a motor inertia per joint). Not in the URDF (urdfdom has no
//                 such field): a plant parameter. Static torques do not depend on it, so gravity
//                 identification is unchanged; without it the wrist links (0.02–0.066 kg) are
//                 too light for RK4 at 0.5 ms — see `armature` below.
//   τ_friction    viscous b q̇ + Coulomb f_c tanh(q̇ / ε)
//   τ_unmodeled   effects a rigid-body gravity regressor cannot represent, as on the real arm:
//                 a spring on wrist pitch k_s (q5 − q5_rest) and cable/counterweight residuals
//                 k3 q³ per joint (reference.md §3)
//   τ_stop        stiff damped stops at the joint limits
//   F_H_M         external force at the handle H, expressed in the MTM base M (the hand)
// The operator's hand mass m_h rides on the handle: M ← M + m_h J_vᵀ J_v (its J̇ term is
// neglected: the hand is slow).
#pragma once

#include <palpate/robot/robot_model.hpp>

#include <Eigen/Cholesky>

#include <string>
#include <vector>

namespace palpate::sim {

struct MtmPlantParams {
  Eigen::VectorXd armature;         ///< kg·m², per joint: reflected rotor inertia J_r N², on M's diagonal
  Eigen::VectorXd viscous;          ///< N·m·s/rad, per joint
  Eigen::VectorXd coulomb;          ///< N·m, per joint
  double coulomb_velocity = 0.02;   ///< rad/s, width of the tanh (defaults(): 0.002)
  bool unmodeled_effects = true;    ///< spring and cable residuals on/off
  double wrist_spring = 0.03;       ///< N·m/rad on joint 5 (wrist pitch)
  double wrist_spring_rest = 0.0;   ///< rad
  Eigen::VectorXd cable_cubic;      ///< N·m/rad³ per joint
  double stop_stiffness = 30.0;     ///< N·m/rad beyond a limit
  double stop_damping = 0.5;        ///< N·m·s/rad beyond a limit
  double hand_mass = 0.0;           ///< kg, added at the handle
  double step_s = 0.0002;           ///< RK4 step
  /// The defaults used by mtm_sim: the motors' armature, small joint friction, the unmodeled
  /// effects on.
  static MtmPlantParams defaults(int dof);
  /// The URDF's rigid body alone — no armature, no friction, no damping, no unmodeled
  /// effects, no stops: a conservative plant.
  static MtmPlantParams ideal(int dof);
};

class MtmPlant {
 public:
  MtmPlant(const robot::Model& model, const MtmPlantParams& params);
  void reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  /// Advance `duration_s` (a whole number of RK4 steps, at least one) holding τ_motor and
  /// F_H_M constant (zero-order hold). Does not allocate.
  void advance(const Eigen::VectorXd& tau_motor, const Eigen::Vector3d& F_H_M, double duration_s);
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qd() const { return qd_; }
  /// Effort the motors applied over the last advance (what a real arm reports).
  const Eigen::VectorXd& effort() const { return tau_applied_; }
  double time_s() const { return t_; }
  /// Kinetic (armature included) + potential energy of the arm (J).
  double energy();
  /// τ_unmodeled at q (N·m): what a rigid-body model misses when holding the arm still.
  Eigen::VectorXd unmodeled_torque(const Eigen::VectorXd& q) const;
  const robot::Model& model() const { return model_; }
  /// Integration steps that produced non-finite numbers and were undone (state kept,
  /// velocity zeroed): a simulation safeguard, so no NaN leaves the plant.
  uint64_t diverged_steps() const { return diverged_; }
  /// Handle pose X_MH for the current state (uses the plant's own Data).
  const Eigen::Isometry3d& handle_pose();
  /// Handle velocity v_MH_M (m/s).
  Eigen::Vector3d handle_velocity();

 private:
  void acceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::VectorXd& qdd);
  const robot::Model& model_;
  MtmPlantParams p_;
  robot::Data data_;
  Eigen::VectorXd q_, qd_, tau_motor_, tau_applied_, rhs_;
  Eigen::Vector3d F_H_M_ = Eigen::Vector3d::Zero();
  Eigen::MatrixXd M_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  Eigen::VectorXd k1q_, k1v_, k2q_, k2v_, k3q_, k3v_, k4q_, k4v_, qt_, vt_;
  double t_ = 0;
  uint64_t diverged_ = 0;
};

}  // namespace palpate::sim

namespace palpate::sim {

/// The joint PD the dVRK runs for servo_jp (its MTM gains, reference.md §3):
/// τ = K_p (q_d − q) − K_d q̇. Holding still, its output is exactly the holding torque.
struct JointServo {
  Eigen::VectorXd kp, kd;
  static JointServo dvrk_mtm();
  Eigen::VectorXd torque(const Eigen::VectorXd& q_d, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const {
    return kp.cwiseProduct(q_d - q) - kd.cwiseProduct(qd);
  }
};

}  // namespace palpate::sim

namespace palpate::sim {

/// A waypoint of the operator's scripted path: reach p_M (handle position, MTM base frame)
/// at t_s, moving smoothly (smoothstep) from the previous waypoint.
struct Waypoint {
  double t_s = 0;
  Eigen::Vector3d p_M = Eigen::Vector3d::Zero();
};

/// The simulated surgeon's hand: a spring–damper pulling the handle along a scripted path,
///   F_H_M = K_h (p_des(t) − p_H) + B_h (v_des(t) − v_H)
/// plus the grip that holds the gimbal (wrist joints 4–7) at its start angles,
///   τ_grip = −K_w (q_w − q_w0) − B_w q̇_w.
/// Its mass rides on the handle (MtmPlantParams::hand_mass).
struct OperatorHand {
  double stiffness = 200;      ///< K_h, N/m
  double damping = 5;          ///< B_h, N·s/m
  double mass = 0.3;           ///< kg
  double wrist_stiffness = 0.5;  ///< K_w, N·m/rad
  double wrist_damping = 0.02;   ///< B_w, N·m·s/rad
  std::vector<Waypoint> path;

  /// Desired position and velocity at t (holds the last waypoint afterwards).
  void desired(double t_s, Eigen::Vector3d& p_M, Eigen::Vector3d& v_M) const;
  Eigen::Vector3d force(double t_s, const Eigen::Vector3d& p_H_M, const Eigen::Vector3d& v_H_M) const;
  /// τ_grip into `tau` (joints 4.. only; the rest zero). Does not allocate.
  void grip(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& q_hold,
            Eigen::VectorXd& tau) const;
  /// Reads {stiffness, damping, mass, wrist_stiffness, wrist_damping, path: [{t, p: [x,y,z]}]};
  /// throws std::runtime_error naming the file and key on bad input.
  static OperatorHand from_yaml_file(const std::string& path);
};

}  // namespace palpate::sim
