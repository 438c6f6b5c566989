#include <palpate/sim/mtm_plant.hpp>

#include <cmath>
#include <stdexcept>

namespace palpate::sim {

MtmPlantParams MtmPlantParams::defaults(int dof) {
  MtmPlantParams p;
  // The motors' armature J_r·N² (kg·m²): plausible, not identified — a geared DC motor's rotor
  // (1e-7–1e-6 kg·m²) through its capstan or gearhead ratio squared (20–60). dVRK dynamic
  // identifications carry it per joint (Wang et al. 2019's package: a motor inertia per joint;
  // on a joint whose rotor moves with it alone it lumps into the link's inertia about that axis).
  // It keeps the wrist integrable: with the URDF's 1e-5–5e-5 kg·m² alone, a joint stop's damping
  // (0.5 N·m·s/rad) puts a plant eigenvalue near −0.5/I ≈ −1.4e4 /s on wrist yaw, far outside
  // RK4's stability interval h·λ ∈ (−2.79, 0) at h = 0.5 ms (test AWristStopHoldsUnderATorqueHeldFor2ms).
  p.armature = Eigen::VectorXd::Zero(dof);
  if (dof == 7) p.armature << 3e-3, 3e-3, 3e-3, 3e-4, 2e-4, 2e-4, 1.5e-4;
  // Small, dVRK-like joint friction (the real arm is back-drivable).
  p.viscous = Eigen::VectorXd::Constant(dof, 0.002);
  p.coulomb = Eigen::VectorXd::Constant(dof, 0.001);
  if (dof >= 3) {
    p.viscous.head(3) << 0.05, 0.08, 0.05;
    p.coulomb.head(3) << 0.03, 0.05, 0.03;
  }
  // Coulomb friction's tanh 2 mrad/s wide: below its breakaway torque friction holds a real
  // arm, and a smooth model only comes near that if its width is small. At 0.02 rad/s the
  // shipped identified compensation's residual (up to 0.05 N·m on joint 2, the wrist spring and
  // cable terms no gravity model has) let the arm left alone sag away at 25 mm/s; at 2 mrad/s it
  // creeps 0.6 mm/s (test LeftAloneUnderTheShippedCompensationItStaysPut). The slope f_c/ε,
  // 25 N·m·s/rad on joint 2, keeps h·λ well inside RK4's interval with the armature.
  p.coulomb_velocity = 0.002;
  p.cable_cubic = Eigen::VectorXd::Zero(dof);
  if (dof >= 4) p.cable_cubic.head(4) << 0.02, 0.08, 0.05, 0.01;
  return p;
}

MtmPlantParams MtmPlantParams::ideal(int dof) {
  MtmPlantParams p;
  p.armature = Eigen::VectorXd::Zero(dof);
  p.viscous = Eigen::VectorXd::Zero(dof);
  p.coulomb = Eigen::VectorXd::Zero(dof);
  p.cable_cubic = Eigen::VectorXd::Zero(dof);
  p.unmodeled_effects = false;
  p.wrist_spring = 0;
  p.stop_stiffness = 0;
  p.stop_damping = 0;
  return p;
}

MtmPlant::MtmPlant(const robot::Model& model, const MtmPlantParams& params)
    : model_(model), p_(params), data_(model) {
  const int n = model.dof();
  if (p_.armature.size() != n || p_.viscous.size() != n || p_.coulomb.size() != n || p_.cable_cubic.size() != n)
    throw std::invalid_argument("MtmPlant: armature, friction and cable parameters need one value per joint");
  if (!p_.armature.allFinite() || (p_.armature.array() < 0).any())
    throw std::invalid_argument("MtmPlant: armature must be finite and >= 0");
  if (!(p_.step_s > 0)) throw std::invalid_argument("MtmPlant: step_s must be > 0");
  for (Eigen::VectorXd* v : {&q_, &qd_, &tau_motor_, &tau_applied_, &rhs_, &k1q_, &k1v_, &k2q_, &k2v_, &k3q_,
                             &k3v_, &k4q_, &k4v_, &qt_, &vt_})
    *v = Eigen::VectorXd::Zero(n);
  M_ = Eigen::MatrixXd::Zero(n, n);
  ldlt_ = Eigen::LDLT<Eigen::MatrixXd>(n);
}

void MtmPlant::reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  q_ = q;
  qd_ = qd;
  t_ = 0;
}

Eigen::VectorXd MtmPlant::unmodeled_torque(const Eigen::VectorXd& q) const {
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(q.size());
  if (!p_.unmodeled_effects) return tau;
  tau = p_.cable_cubic.cwiseProduct(q.cwiseProduct(q).cwiseProduct(q));
  if (q.size() >= 5) tau(4) += p_.wrist_spring * (q(4) - p_.wrist_spring_rest);
  return tau;
}

void MtmPlant::acceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::VectorXd& qdd) {
  const int n = model_.dof();
  robot::mass_matrix(model_, data_, q);
  robot::coriolis(model_, data_, q, qd);
  robot::gravity(model_, data_, q);
  M_ = data_.M;
  M_.diagonal() += p_.armature;
  rhs_ = tau_motor_ - data_.c - data_.g;
  if (p_.hand_mass > 0 || F_H_M_.squaredNorm() > 0) {
    robot::jacobian(model_, data_, q);
    const auto Jv = data_.J_BT.topRows<3>();
    if (p_.hand_mass > 0) M_.noalias() += p_.hand_mass * Jv.transpose() * Jv;
    rhs_.noalias() += Jv.transpose() * F_H_M_;
  }
  for (int i = 0; i < n; ++i) {
    rhs_(i) -= p_.viscous(i) * qd(i) + p_.coulomb(i) * std::tanh(qd(i) / p_.coulomb_velocity);
    if (p_.unmodeled_effects) {
      rhs_(i) -= p_.cable_cubic(i) * q(i) * q(i) * q(i);
      if (i == 4) rhs_(i) -= p_.wrist_spring * (q(i) - p_.wrist_spring_rest);
    }
    if (p_.stop_stiffness > 0) {
      if (q(i) > model_.upper()(i)) rhs_(i) -= p_.stop_stiffness * (q(i) - model_.upper()(i)) + p_.stop_damping * qd(i);
      if (q(i) < model_.lower()(i)) rhs_(i) -= p_.stop_stiffness * (q(i) - model_.lower()(i)) + p_.stop_damping * qd(i);
    }
  }
  ldlt_.compute(M_);
  qdd = ldlt_.solve(rhs_);
}

void MtmPlant::advance(const Eigen::VectorXd& tau_motor, const Eigen::Vector3d& F_H_M, double duration_s) {
  tau_motor_ = tau_motor;
  tau_applied_ = tau_motor;
  F_H_M_ = F_H_M;
  const int steps = std::max(1, static_cast<int>(std::lround(duration_s / p_.step_s)));
  const double h = duration_s / steps;
  for (int s = 0; s < steps; ++s) {
    // Classical RK4 on (q, q̇).
    k1q_ = qd_;
    acceleration(q_, qd_, k1v_);
    qt_ = q_ + 0.5 * h * k1q_;
    vt_ = qd_ + 0.5 * h * k1v_;
    k2q_ = vt_;
    acceleration(qt_, vt_, k2v_);
    qt_ = q_ + 0.5 * h * k2q_;
    vt_ = qd_ + 0.5 * h * k2v_;
    k3q_ = vt_;
    acceleration(qt_, vt_, k3v_);
    qt_ = q_ + h * k3q_;
    vt_ = qd_ + h * k3v_;
    k4q_ = vt_;
    acceleration(qt_, vt_, k4v_);
    qt_ = q_ + (h / 6) * (k1q_ + 2 * k2q_ + 2 * k3q_ + k4q_);
    vt_ = qd_ + (h / 6) * (k1v_ + 2 * k2v_ + 2 * k3v_ + k4v_);
    if (qt_.allFinite() && vt_.allFinite()) {
      q_ = qt_;
      qd_ = vt_;
    } else {
      ++diverged_;  // keep the last finite configuration, at rest
      qd_.setZero();
    }
    t_ += h;
  }
}

double MtmPlant::energy() {
  robot::mass_matrix(model_, data_, q_);
  const double T = 0.5 * qd_.dot(data_.M * qd_) + 0.5 * qd_.dot(p_.armature.cwiseProduct(qd_));
  return T + robot::potential_energy(model_, data_, q_);
}

const Eigen::Isometry3d& MtmPlant::handle_pose() {
  robot::forward_kinematics(model_, data_, q_);
  return data_.X_BT;
}

Eigen::Vector3d MtmPlant::handle_velocity() {
  robot::jacobian(model_, data_, q_);
  return data_.J_BT.topRows<3>() * qd_;
}

}  // namespace palpate::sim

namespace palpate::sim {

JointServo JointServo::dvrk_mtm() {
  JointServo s;
  s.kp = Eigen::VectorXd(7);
  s.kd = Eigen::VectorXd(7);
  s.kp << 100, 80, 80, 3, 1, 0.4, 0.15;
  s.kd << 10, 5, 5, 0.35, 0.028, 0.015, 0.005;
  return s;
}

}  // namespace palpate::sim

#include <yaml-cpp/yaml.h>

namespace palpate::sim {

void OperatorHand::desired(double t, Eigen::Vector3d& p, Eigen::Vector3d& v) const {
  v.setZero();
  if (path.empty()) {
    p.setZero();
    return;
  }
  if (t <= path.front().t_s) {
    p = path.front().p_M;
    return;
  }
  for (size_t i = 1; i < path.size(); ++i) {
    const Waypoint& a = path[i - 1];
    const Waypoint& b = path[i];
    if (t < b.t_s) {
      const double T = b.t_s - a.t_s;
      const double s = (t - a.t_s) / T;
      const double h = s * s * (3 - 2 * s);     // smoothstep
      const double dh = 6 * s * (1 - s) / T;    // its time derivative
      p = a.p_M + h * (b.p_M - a.p_M);
      v = dh * (b.p_M - a.p_M);
      return;
    }
  }
  p = path.back().p_M;
}

Eigen::Vector3d OperatorHand::force(double t, const Eigen::Vector3d& p_H, const Eigen::Vector3d& v_H) const {
  Eigen::Vector3d p, v;
  desired(t, p, v);
  return stiffness * (p - p_H) + damping * (v - v_H);
}

void OperatorHand::grip(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& q_hold,
                        Eigen::VectorXd& tau) const {
  tau.setZero();
  for (int i = 3; i < q.size(); ++i) tau(i) = -wrist_stiffness * (q(i) - q_hold(i)) - wrist_damping * qd(i);
}

OperatorHand OperatorHand::from_yaml_file(const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file + ": cannot read the scenario: " + e.what());
  }
  OperatorHand h;
  auto number = [&](const char* key, double& out, double lo, double hi) {
    if (!root[key]) return;
    try {
      out = root[key].as<double>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error(file + ": '" + key + "' must be a number");
    }
    if (!std::isfinite(out) || out < lo || out > hi)
      throw std::runtime_error(file + ": '" + key + "' must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  };
  for (const auto& kv : root) {
    const std::string k = kv.first.as<std::string>();
    if (k != "stiffness" && k != "damping" && k != "mass" && k != "wrist_stiffness" && k != "wrist_damping" && k != "path")
      throw std::runtime_error(file + ": unknown key '" + k + "'");
  }
  number("stiffness", h.stiffness, 0, 5000);
  number("damping", h.damping, 0, 500);
  number("mass", h.mass, 0, 5);
  number("wrist_stiffness", h.wrist_stiffness, 0, 50);
  number("wrist_damping", h.wrist_damping, 0, 5);
  const YAML::Node path = root["path"];
  if (!path || !path.IsSequence() || path.size() == 0) throw std::runtime_error(file + ": 'path' must be a non-empty list");
  double last = -INFINITY;
  for (size_t i = 0; i < path.size(); ++i) {
    const std::string where = file + ": path[" + std::to_string(i) + "]";
    if (!path[i]["t"] || !path[i]["p"] || !path[i]["p"].IsSequence() || path[i]["p"].size() != 3)
      throw std::runtime_error(where + " needs t (s) and p: [x, y, z] (m)");
    Waypoint w;
    w.t_s = path[i]["t"].as<double>();
    for (int k = 0; k < 3; ++k) w.p_M(k) = path[i]["p"][k].as<double>();
    if (!std::isfinite(w.t_s) || !w.p_M.allFinite()) throw std::runtime_error(where + " is not finite");
    if (w.t_s <= last) throw std::runtime_error(where + ": times must increase");
    last = w.t_s;
    h.path.push_back(w);
  }
  return h;
}

}  // namespace palpate::sim
