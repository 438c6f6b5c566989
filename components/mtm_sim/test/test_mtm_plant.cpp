#include <palpate/base/data_path.hpp>
#include <palpate/gravity_id/gravity_id.hpp>
#include <palpate/sim/mtm_plant.hpp>

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <complex>
#include <cstdio>
#include <cstdlib>

using namespace palpate;
using Eigen::VectorXd;

namespace {
robot::Model mtm() {
  return robot::Model::from_urdf_file(palpate::data_dir() + "/config/mtm.urdf", "MTMR_base", "MTMR_tool");
}
VectorXd start() {
  VectorXd q(7);
  q << 0.1, 0.4, -0.3, 0.5, 0.2, 0.1, 0.0;
  return q;
}
}  // namespace

TEST(MtmPlant, ConservesEnergyWithoutDampingOrInput) {
  const robot::Model model = mtm();
  sim::MtmPlant plant(model, sim::MtmPlantParams::ideal(7));
  VectorXd qd(7);
  qd << 0.3, -0.2, 0.4, 1.0, -0.5, 0.8, 1.2;
  plant.reset(start(), qd);
  const double E0 = plant.energy();
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {  // 2 s, unforced, falling and swinging under gravity
    plant.advance(VectorXd::Zero(7), Eigen::Vector3d::Zero(), 0.001);
    worst = std::max(worst, std::abs(plant.energy() - E0));
  }
  EXPECT_GT((plant.q() - start()).norm(), 0.1) << "the arm should have moved";
  EXPECT_LT(worst, 1e-6 * std::max(1.0, std::abs(E0))) << "E0 = " << E0;
}

TEST(MtmPlant, HoldsStillUnderGravityCompensationAndDriftsWithout) {
  const robot::Model model = mtm();
  sim::MtmPlantParams params = sim::MtmPlantParams::ideal(7);
  sim::MtmPlant plant(model, params);
  robot::Data data(model);
  plant.reset(start(), VectorXd::Zero(7));
  robot::gravity(model, data, start());
  const VectorXd G = data.g;
  for (int k = 0; k < 500; ++k) plant.advance(G, Eigen::Vector3d::Zero(), 0.001);
  EXPECT_LT((plant.q() - start()).norm(), 1e-6);
  plant.reset(start(), VectorXd::Zero(7));
  for (int k = 0; k < 500; ++k) plant.advance(VectorXd::Zero(7), Eigen::Vector3d::Zero(), 0.001);
  EXPECT_GT((plant.q() - start()).norm(), 1e-3);
}

TEST(MtmPlant, FrictionDissipatesEnergy) {
  const robot::Model model = mtm();
  sim::MtmPlantParams params = sim::MtmPlantParams::defaults(7);
  params.unmodeled_effects = false;
  params.stop_stiffness = 0;
  sim::MtmPlant plant(model, params);
  const VectorXd qd0 = VectorXd::Constant(7, 0.5);
  plant.reset(start(), qd0);
  robot::Data data(model);
  auto kinetic = [&] {
    robot::mass_matrix(model, data, plant.q());
    return 0.5 * plant.qd().dot(data.M * plant.qd());
  };
  // With gravity cancelled by the motors, dT/dt = −q̇ᵀ τ_friction ≤ 0.
  const double T0 = kinetic();
  double prev = T0;
  for (int k = 0; k < 300; ++k) {
    robot::gravity(model, data, plant.q());
    plant.advance(data.g, Eigen::Vector3d::Zero(), 0.001);
    const double T = kinetic();
    EXPECT_LE(T, prev + 1e-6 * T0) << "step " << k;
    prev = T;
  }
  EXPECT_LT(prev, 0.9 * T0);  // 0.3 s of the default (small) friction
}

TEST(MtmPlant, UnmodeledEffectsNeedExtraHoldingTorque) {
  const robot::Model model = mtm();
  sim::MtmPlant plant(model, sim::MtmPlantParams::defaults(7));
  const VectorXd extra = plant.unmodeled_torque(start());
  EXPECT_GT(extra.cwiseAbs().maxCoeff(), 1e-3);
  sim::MtmPlantParams off = sim::MtmPlantParams::defaults(7);
  off.unmodeled_effects = false;
  EXPECT_EQ(sim::MtmPlant(model, off).unmodeled_torque(start()).cwiseAbs().maxCoeff(), 0.0);
}

TEST(MtmPlant, HandForceMovesTheHandleAlongIt) {
  const robot::Model model = mtm();
  sim::MtmPlant plant(model, sim::MtmPlantParams::ideal(7));
  robot::Data data(model);
  plant.reset(start(), VectorXd::Zero(7));
  const Eigen::Vector3d p0 = plant.handle_pose().translation();
  const Eigen::Vector3d F(0, 2.0, 0);
  for (int k = 0; k < 50; ++k) {
    robot::gravity(model, data, plant.q());
    plant.advance(data.g, F, 0.001);
  }
  const Eigen::Vector3d dp = plant.handle_pose().translation() - p0;
  EXPECT_GT(dp.dot(F.normalized()), 0.5 * dp.norm()) << dp.transpose();
}

TEST(MtmPlant, AdvanceDoesNotAllocate) {
  const robot::Model model = mtm();
  sim::MtmPlantParams params = sim::MtmPlantParams::defaults(7);
  params.hand_mass = 0.3;
  sim::MtmPlant plant(model, params);
  plant.reset(start(), VectorXd::Zero(7));
  const VectorXd tau = VectorXd::Constant(7, 0.1);
  plant.advance(tau, Eigen::Vector3d(1, 0, 0), 0.001);
  palpate::test::CountAllocations counter;
  for (int k = 0; k < 20; ++k) plant.advance(tau, Eigen::Vector3d(1, 0, 0), 0.001);
  EXPECT_EQ(counter.count(), 0u);
}

TEST(MtmPlant, ArmatureAddsToTheInertiaAndTheKineticEnergy) {
  const robot::Model model = mtm();
  sim::MtmPlantParams params = sim::MtmPlantParams::ideal(7);
  params.armature = sim::MtmPlantParams::defaults(7).armature;
  ASSERT_GT(params.armature.minCoeff(), 0.0);
  robot::Data data(model);
  // From rest under exact gravity compensation plus a small torque, the first acceleration is
  // (M + I_a)⁻¹ Δτ, solved here independently of the plant.
  const VectorXd dtau = (VectorXd(7) << 0.01, -0.02, 0.01, 0.002, -0.001, 0.001, 0.0005).finished();
  robot::gravity(model, data, start());
  const VectorXd tau = data.g + dtau;
  robot::mass_matrix(model, data, start());
  Eigen::MatrixXd M = data.M;
  M.diagonal() += params.armature;
  const VectorXd qdd_expected = M.ldlt().solve(dtau);
  sim::MtmPlant plant(model, params);
  plant.reset(start(), VectorXd::Zero(7));
  const double h = 1e-6;
  plant.advance(tau, Eigen::Vector3d::Zero(), h);
  const VectorXd qdd = plant.qd() / h;
  EXPECT_LT((qdd - qdd_expected).cwiseAbs().maxCoeff(), 1e-3 * qdd_expected.cwiseAbs().maxCoeff()) << qdd.transpose();
  robot::mass_matrix(model, data, start());
  const VectorXd qdd_rigid = data.M.ldlt().solve(dtau);
  EXPECT_GT((qdd - qdd_rigid).cwiseAbs().maxCoeff(), 0.1 * qdd_rigid.cwiseAbs().maxCoeff()) << "armature made no difference";
  // Energy, armature included, is still conserved by the unforced, undamped plant.
  VectorXd qd(7);
  qd << 0.3, -0.2, 0.4, 1.0, -0.5, 0.8, 1.2;
  plant.reset(start(), qd);
  const double E0 = plant.energy();
  robot::mass_matrix(model, data, start());
  EXPECT_NEAR(E0 - robot::potential_energy(model, data, start()),
              0.5 * qd.dot(data.M * qd) + 0.5 * qd.dot(params.armature.cwiseProduct(qd)), 1e-12);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    plant.advance(VectorXd::Zero(7), Eigen::Vector3d::Zero(), 0.001);
    worst = std::max(worst, std::abs(plant.energy() - E0));
  }
  EXPECT_LT(worst, 1e-6 * std::max(1.0, std::abs(E0)));
}

namespace {
/// What mtm_sim does in the real-time graph at 500 Hz: the command computed from one sample
/// is held for 2 ms (zero-order hold) while RK4 advances at 0.5 ms.
constexpr double kHold_s = 0.002, kStep_s = 0.0005;

/// Π by least squares of the regressor on the plant's exact holding torques (G and the
/// unmodeled effects) at `count` configurations: gravity_id's identification without its
/// settling noise. Like it, it cannot represent the wrist spring and cable residuals.
VectorXd least_squares_gravity(const robot::Model& model, const sim::MtmPlant& plant, int count) {
  robot::Data data(model);
  const int n = model.dof(), p = static_cast<int>(4 * model.massive_links().size());
  Eigen::MatrixXd Y(n * count, p);
  VectorXd tau(n * count);
  std::srand(7);
  for (int c = 0; c < count; ++c) {
    VectorXd q(n);
    for (int i = 0; i < n; ++i) {
      const double lo = std::max(model.lower()(i), -2.0), hi = std::min(model.upper()(i), 2.0);
      q(i) = lo + (hi - lo) * (0.15 + 0.7 * std::rand() / double(RAND_MAX));
    }
    robot::gravity_regressor(model, data, q);
    Y.middleRows(n * c, n) = data.Y;
    robot::gravity(model, data, q);
    tau.segment(n * c, n) = data.g + plant.unmodeled_torque(q);
  }
  return Y.completeOrthogonalDecomposition().solve(tau);
}
}  // namespace

TEST(MtmPlant, AWristStopHoldsUnderATorqueHeldFor2ms) {
  // Wrist yaw 15 mrad beyond its stop, exact gravity compensation sampled and held for 2 ms.
  // Without the motors' armature the stop's damping gave an eigenvalue of −14 000 /s on the
  // 4e-5 kg·m² wrist, h·λ = −7.2, outside RK4's stability interval: the plant diverged at once.
  const robot::Model model = mtm();
  sim::MtmPlantParams params = sim::MtmPlantParams::defaults(7);
  params.step_s = kStep_s;
  sim::MtmPlant plant(model, params);
  robot::Data data(model);
  VectorXd q = VectorXd::Zero(7);
  q(2) = 0.2;
  q(5) = model.upper()(5) + 0.015;
  plant.reset(q, VectorXd::Zero(7));
  for (int k = 0; k < 500; ++k) {  // 1 s
    robot::gravity(model, data, plant.q());
    plant.advance(data.g + plant.unmodeled_torque(plant.q()), Eigen::Vector3d::Zero(), kHold_s);
  }
  EXPECT_EQ(plant.diverged_steps(), 0u);
  ASSERT_TRUE(plant.q().allFinite());
  // The stop (30 N·m/rad) pushed it back to within a few mrad of the limit, and it rests.
  EXPECT_LT(std::abs(plant.q()(5) - model.upper()(5)), 0.005) << plant.q().transpose();
  EXPECT_LT(plant.qd().cwiseAbs().maxCoeff(), 0.01) << plant.qd().transpose();
}

namespace {
/// The largest RK4 amplification |R(h·λ)|, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, over the fast
/// modes λ (|h·λ| > 0.05) of the plant linearized at (q, q̇ = 0) under its holding torque
/// (finite differences of the first acceleration, which one tiny RK4 step returns); `worst_hl`
/// gets that mode's h·λ. Slow modes are left out: there RK4 follows e^{hλ}, growing or not as
/// the physics says (the counterweighted arm has a slowly unstable one).
double worst_rk4_gain(const robot::Model& model, const sim::MtmPlantParams& params, const VectorXd& q0,
                      std::complex<double>& worst_hl) {
  const int n = model.dof();
  robot::Data data(model);
  robot::gravity(model, data, q0);
  const VectorXd hold = data.g + sim::MtmPlant(model, params).unmodeled_torque(q0);
  auto qdd = [&](const VectorXd& q, const VectorXd& qd) {
    sim::MtmPlant p(model, params);
    p.reset(q, qd);
    const double dt = 1e-9;
    p.advance(hold, Eigen::Vector3d::Zero(), dt);
    return VectorXd((p.qd() - qd) / dt);
  };
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  A.topRightCorner(n, n).setIdentity();
  const double e = 1e-7;
  const VectorXd zero = VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    const VectorXd dj = VectorXd::Unit(n, j) * e;
    A.block(n, j, n, 1) = (qdd(q0 + dj, zero) - qdd(q0 - dj, zero)) / (2 * e);
    A.block(n, n + j, n, 1) = (qdd(q0, dj) - qdd(q0, -dj)) / (2 * e);
  }
  const Eigen::VectorXcd lambda = Eigen::EigenSolver<Eigen::MatrixXd>(A).eigenvalues();
  double worst = 0;
  for (int i = 0; i < lambda.size(); ++i) {
    const std::complex<double> z = params.step_s * lambda(i);
    if (std::abs(z) < 0.05) continue;
    const double gain = std::abs(1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0);
    if (gain > worst) {
      worst = gain;
      worst_hl = z;
    }
  }
  return worst;
}
}  // namespace

TEST(MtmPlant, AtAWristStopEveryModeIsInsideRk4sStabilityRegion) {
  // The cause of the divergence, measured: on wrist yaw's stop the fastest mode of the URDF's
  // rigid body is −stop_damping / I ≈ −1.4e4 /s; RK4 at 0.5 ms amplifies it. The armature
  // brings every fast mode inside the region.
  const robot::Model model = mtm();
  sim::MtmPlantParams params = sim::MtmPlantParams::defaults(7);
  params.step_s = kStep_s;
  VectorXd q = VectorXd::Zero(7);
  q(2) = 0.2;
  q(5) = model.upper()(5) + 0.015;
  std::complex<double> hl;
  const double with = worst_rk4_gain(model, params, q, hl);
  std::printf("with the armature: worst |R| = %.3f at h·lambda = %.2f%+.2fi\n", with, hl.real(), hl.imag());
  EXPECT_LE(with, 1.0);
  params.armature.setZero();
  const double without = worst_rk4_gain(model, params, q, hl);
  std::printf("without: worst |R| = %.1f at h·lambda = %.2f%+.2fi\n", without, hl.real(), hl.imag());
  EXPECT_GT(without, 10.0);
  EXPECT_LT(hl.real(), -2.79);
}

TEST(MtmPlant, LeftAloneUnderIdentifiedCompensationItStaysPut) {
  // The arm at mtm_sim's start pose with the gimbal flopped against its wrist-yaw stop, no
  // hand, compensated by an identified gravity model sampled every 2 ms: bounded, and the
  // handle drifts less than 1 mm/s over 8 s.
  const robot::Model model = mtm();
  sim::MtmPlantParams params = sim::MtmPlantParams::defaults(7);
  params.step_s = kStep_s;
  sim::MtmPlant plant(model, params);
  const VectorXd pi = least_squares_gravity(model, plant, 60);
  robot::Data data(model);
  VectorXd q = VectorXd::Zero(7);
  q(2) = 0.2;
  q(5) = model.upper()(5) + 0.005;
  plant.reset(q, VectorXd::Zero(7));
  double worst_speed = 0;
  Eigen::Vector3d p_settled = Eigen::Vector3d::Zero();
  const double settle_s = 0.5, end_s = 8.0;
  for (int k = 0; k * kHold_s < end_s; ++k) {
    robot::gravity_regressor(model, data, plant.q());
    plant.advance(data.Y * pi, Eigen::Vector3d::Zero(), kHold_s);
    if (!plant.q().allFinite() || plant.diverged_steps() > 0) break;
    if (plant.time_s() >= settle_s) {
      if (p_settled.isZero()) p_settled = plant.handle_pose().translation();
      worst_speed = std::max(worst_speed, plant.handle_velocity().norm());
    }
  }
  ASSERT_EQ(plant.diverged_steps(), 0u) << "at t = " << plant.time_s() << " s";
  ASSERT_TRUE(plant.q().allFinite());
  const double drift = (plant.handle_pose().translation() - p_settled).norm() / (end_s - settle_s);
  std::printf("handle drift %.3f mm/s, peak speed %.3f mm/s\n", 1e3 * drift, 1e3 * worst_speed);
  EXPECT_LT(drift, 1e-3);
  EXPECT_LT(worst_speed, 1e-3);
}

TEST(MtmPlant, LeftAloneUnderTheShippedCompensationItStaysPut) {
  // What mtm_sim and mtm_control do in the graphs when the operator lets go: the arm at
  // q_start = [0, 0, 0.2, 0, 0, 0, 0], compensated by the shipped config/mtm_gravity.yaml (an
  // identification with held-out error up to 0.05 N·m on joint 2: the plant's wrist spring and
  // cable residuals are not in a gravity model). Coulomb friction below its breakaway torque
  // holds a real arm; with the tanh 0.02 rad/s wide the arm sagged away (25 mm/s over 9 s,
  // speeding up; in the real-time graph 5–10 mm/s was seen).
  const robot::Model model = mtm();
  sim::MtmPlantParams params = sim::MtmPlantParams::defaults(7);
  params.step_s = kStep_s;
  sim::MtmPlant plant(model, params);
  const VectorXd pi = gravity_id::read_parameters(palpate::data_dir() + "/config/mtm_gravity.yaml", model);
  robot::Data data(model);
  VectorXd q = VectorXd::Zero(7);
  q(2) = 0.2;
  plant.reset(q, VectorXd::Zero(7));
  Eigen::Vector3d p_settled = Eigen::Vector3d::Zero();
  double worst_speed = 0;
  const double settle_s = 1.0, end_s = 10.0;
  for (int k = 0; k * kHold_s < end_s; ++k) {
    robot::gravity_regressor(model, data, plant.q());
    plant.advance(data.Y * pi, Eigen::Vector3d::Zero(), kHold_s);
    ASSERT_TRUE(plant.q().allFinite());
    if (plant.time_s() >= settle_s) {
      if (p_settled.isZero()) p_settled = plant.handle_pose().translation();
      worst_speed = std::max(worst_speed, plant.handle_velocity().norm());
    }
  }
  const double drift = (plant.handle_pose().translation() - p_settled).norm() / (end_s - settle_s);
  std::printf("shipped compensation: handle drift %.3f mm/s, peak speed %.3f mm/s after %.0f s\n", 1e3 * drift,
              1e3 * worst_speed, settle_s);
  EXPECT_EQ(plant.diverged_steps(), 0u);
  EXPECT_LT(drift, 1e-3);
}

TEST(OperatorHand, ScenarioFileAndPath) {
  const std::string path = testing::TempDir() + "/scenario.yaml";
  auto write = [&](const char* text) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text, f);
    std::fclose(f);
  };
  write("stiffness: 300\ndamping: 4\nmass: 0.2\npath:\n  - {t: 0, p: [0, -0.3, 0]}\n  - {t: 1, p: [0, -0.4, 0]}\n");
  const sim::OperatorHand h = sim::OperatorHand::from_yaml_file(path);
  EXPECT_EQ(h.stiffness, 300);
  ASSERT_EQ(h.path.size(), 2u);
  Eigen::Vector3d p, v;
  h.desired(0.5, p, v);  // smoothstep half-way: position mid-way, speed 1.5× the average
  EXPECT_NEAR(p.y(), -0.35, 1e-12);
  EXPECT_NEAR(v.y(), -0.15, 1e-12);
  h.desired(2.0, p, v);
  EXPECT_NEAR(p.y(), -0.4, 1e-12);
  EXPECT_EQ(v.norm(), 0.0);
  // F = K_h (p_des − p) + B_h (v_des − v)
  EXPECT_NEAR(h.force(2.0, Eigen::Vector3d(0, -0.39, 0), Eigen::Vector3d(0, 0.1, 0)).y(), 300 * -0.01 + 4 * -0.1, 1e-12);
  for (const char* bad : {"path: []\n", "stiffness: -1\npath:\n  - {t: 0, p: [0, 0, 0]}\n",
                          "path:\n  - {t: 1, p: [0, 0, 0]}\n  - {t: 0, p: [0, 0, 0]}\n",
                          "path:\n  - {t: 0, p: [0, 0]}\n", "stifness: 3\npath:\n  - {t: 0, p: [0, 0, 0]}\n"}) {
    write(bad);
    EXPECT_THROW(sim::OperatorHand::from_yaml_file(path), std::runtime_error) << bad;
  }
  EXPECT_THROW(sim::OperatorHand::from_yaml_file("/nonexistent.yaml"), std::runtime_error);
}
