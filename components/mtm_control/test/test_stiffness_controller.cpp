// The controller law and each safety mechanism, triggered one by one.
#include <palpate/base/data_path.hpp>
#include <palpate/control/haptic_input.hpp>
#include <palpate/control/stiffness_controller.hpp>

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

using namespace palpate;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {
robot::Model mtm() {
  return robot::Model::from_urdf_file(palpate::data_dir() + "/config/mtm.urdf", "MTMR_base", "MTMR_tool");
}
VectorXd q0() {
  VectorXd q(7);
  q << 0.1, 0.4, -0.3, 0.5, 0.2, 0.1, 0.0;
  return q;
}
struct Fixture : ::testing::Test {
  robot::Model model = mtm();
  robot::Data data{model};
  VectorXd qd = VectorXd::Zero(7);
  control::ControllerParams params;
  Fixture() {
    params.max_force_rate = 1e9;  // off unless a test turns it on
    params.max_torque = VectorXd::Constant(7, 1e3);
  }
  /// A wall through the current handle position, `depth` m deep into it along n.
  control::PlaneFixture wall_at(double depth, const Vector3d& n = Vector3d::UnitY()) {
    robot::forward_kinematics(model, data, q0());
    return control::PlaneFixture{data.X_BT.translation() + depth * n, n};
  }
  VectorXd gravity() {
    robot::gravity(model, data, q0());
    return data.g;
  }
  Eigen::MatrixXd Jv(bool three) {
    robot::jacobian(model, data, q0());
    Eigen::MatrixXd J = data.J_BT.topRows<3>();
    if (three) J.rightCols(4).setZero();
    return J;
  }
};
}  // namespace

TEST_F(Fixture, GravityCompensationAloneOutsideTheWall) {
  control::StiffnessController c(model, model.gravity_parameters(), params);
  const VectorXd tau = c.update_fixture(q0(), qd, wall_at(-0.01), 0.001);  // 1 cm on the free side
  EXPECT_LT((tau - gravity()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(c.force_M().norm(), 0.0);
}

TEST_F(Fixture, WallPushesBackAlongItsNormalThroughTheFirstThreeJoints) {
  control::StiffnessController c(model, model.gravity_parameters(), params);
  const Vector3d n = Vector3d(0, 1, 1).normalized();
  const VectorXd tau = c.update_fixture(q0(), qd, wall_at(0.005, n), 0.001);  // 5 mm deep
  EXPECT_LT((c.force_M() - 400 * 0.005 * n).norm(), 1e-9);
  const VectorXd expected = gravity() + Jv(true).transpose() * (400 * 0.005 * n);
  EXPECT_LT((tau - expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((tau.tail(4) - gravity().tail(4)).cwiseAbs().maxCoeff(), 1e-12) << "no haptic torque on the wrist";
  params.first_three_joints = false;
  control::StiffnessController full(model, model.gravity_parameters(), params);
  const VectorXd tau_full = full.update_fixture(q0(), qd, wall_at(0.005, n), 0.001);
  EXPECT_LT((tau_full - (gravity() + Jv(false).transpose() * (400 * 0.005 * n))).cwiseAbs().maxCoeff(), 1e-9);
}

TEST_F(Fixture, DampingOpposesVelocityIntoTheWall) {
  params.B = Vector3d::Constant(10);
  control::StiffnessController c(model, model.gravity_parameters(), params);
  // Moving into the wall (along −n) at some speed: the force is larger than K δx alone.
  robot::jacobian(model, data, q0());
  const Eigen::MatrixXd Jv = data.J_BT.topRows<3>();
  VectorXd qdot = Jv.completeOrthogonalDecomposition().solve(Vector3d(0, -0.1, 0));
  c.update_fixture(q0(), qdot, wall_at(0.005), 0.001);
  EXPECT_NEAR(c.force_M().y(), 400 * 0.005 + 10 * 0.1, 1e-6);
}

TEST_F(Fixture, ContactFromThePsmFrameGoesThroughTheRegistration) {
  params.R_MS = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix();
  params.B = Vector3d::Constant(5);
  control::StiffnessController c(model, model.gravity_parameters(), params);
  control::HapticInput in;
  in.in_contact = true;
  in.deflection_S = Vector3d(0.004, 0, 0);
  in.velocity_S = Vector3d(-0.02, 0, 0);
  c.update(q0(), qd, in, 0.001);
  // F_S = 400·0.004 + 5·0.02 = 1.7 N along x_S, which is y_M.
  EXPECT_LT((c.force_M() - Vector3d(0, 1.7, 0)).norm(), 1e-9);
}

TEST_F(Fixture, ForceIsSaturated) {
  control::StiffnessController c(model, model.gravity_parameters(), params);
  c.update_fixture(q0(), qd, wall_at(0.2), 0.001);  // 80 N requested
  EXPECT_NEAR(c.force_M().norm(), params.max_force, 1e-9);
  EXPECT_EQ(c.status().force_saturated, 1u);
}

TEST_F(Fixture, ForceRateIsLimited) {
  params.max_force_rate = 500;  // N/s → 0.5 N per 1 ms
  control::StiffnessController c(model, model.gravity_parameters(), params);
  c.update_fixture(q0(), qd, wall_at(0.01), 0.001);  // 4 N requested at once
  EXPECT_NEAR(c.force_M().norm(), 0.5, 1e-9);
  for (int k = 0; k < 7; ++k) c.update_fixture(q0(), qd, wall_at(0.01), 0.001);
  EXPECT_NEAR(c.force_M().norm(), 4.0, 1e-9);
  EXPECT_GE(c.status().rate_limited, 7u);
}

TEST_F(Fixture, TorqueIsSaturatedPerJoint) {
  params.max_torque = VectorXd::Constant(7, 0.05);
  control::StiffnessController c(model, model.gravity_parameters(), params);
  const VectorXd tau = c.update_fixture(q0(), qd, wall_at(0.01), 0.001);
  EXPECT_LE(tau.cwiseAbs().maxCoeff(), 0.05 + 1e-15);
  EXPECT_EQ(c.status().torque_saturated, 1u);
}

TEST_F(Fixture, NonFiniteInputDecaysTheLastCommandToZero) {
  params.fade_s = 0.01;  // 10 updates at 1 ms
  control::StiffnessController c(model, model.gravity_parameters(), params);
  const VectorXd good = c.update_fixture(q0(), qd, wall_at(0.005), 0.001);
  VectorXd bad = q0();
  bad(2) = std::numeric_limits<double>::quiet_NaN();
  double prev = good.norm();
  for (int k = 0; k < 10; ++k) {
    const VectorXd tau = c.update_fixture(bad, qd, wall_at(0.005), 0.001);
    ASSERT_TRUE(tau.allFinite());
    EXPECT_LT(tau.norm(), prev + 1e-12);
    prev = tau.norm();
  }
  EXPECT_EQ(prev, 0.0);
  EXPECT_EQ(c.status().rejected_non_finite, 10u);
  control::HapticInput in;
  in.in_contact = true;
  in.deflection_S = Vector3d(std::numeric_limits<double>::infinity(), 0, 0);
  EXPECT_TRUE(c.update(q0(), qd, in, 0.001).allFinite());
  EXPECT_EQ(c.status().rejected_non_finite, 11u);
}

TEST_F(Fixture, StaleContactFadesTheHapticForceButKeepsGravity) {
  params.fade_s = 0.05;
  control::StiffnessController c(model, model.gravity_parameters(), params);
  control::HapticInput in;
  in.in_contact = true;
  in.deflection_S = Vector3d(0, 0.005, 0);
  c.update(q0(), qd, in, 0.001);
  EXPECT_NEAR(c.force_M().norm(), 2.0, 1e-9);
  in.age_s = 1.0;  // older than input_deadline_s
  for (int k = 0; k < 25; ++k) c.update(q0(), qd, in, 0.001);
  EXPECT_NEAR(c.force_M().norm(), 1.0, 1e-6);  // half-way through the fade
  for (int k = 0; k < 25; ++k) c.update(q0(), qd, in, 0.001);
  EXPECT_EQ(c.force_M().norm(), 0.0);
  EXPECT_LT((c.torque() - gravity()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(c.status().stale_input, 50u);
}

TEST_F(Fixture, BadConstructionIsAnError) {
  EXPECT_THROW(control::StiffnessController(model, VectorXd::Zero(3), params), std::invalid_argument);
  params.K = Vector3d(-1, 0, 0);
  EXPECT_THROW(control::StiffnessController(model, model.gravity_parameters(), params), std::invalid_argument);
}

TEST_F(Fixture, UpdateDoesNotAllocate) {
  control::StiffnessController c(model, model.gravity_parameters(), params);
  const control::PlaneFixture wall = wall_at(0.005);
  control::HapticInput in;
  in.in_contact = true;
  const VectorXd q = q0();
  c.update_fixture(q, qd, wall, 0.001);
  palpate::test::CountAllocations counter;
  for (int k = 0; k < 100; ++k) {
    c.update_fixture(q, qd, wall, 0.001);
    c.update(q, qd, in, 0.001);
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST_F(Fixture, NoContactHeardYetIsStaleNotMalformed) {
  // Before the first ContactState: zero haptic force, gravity kept, counted as stale input
  // (not as a rejected non-finite one).
  control::StiffnessController c(model, model.gravity_parameters(), params);
  const control::HapticInput none = control::haptic_input(nullptr, 123456789);
  EXPECT_FALSE(none.in_contact);
  EXPECT_GT(none.age_s, params.input_deadline_s);
  c.update(q0(), qd, none, 0.001);
  EXPECT_EQ(c.force_M().norm(), 0.0);
  EXPECT_LT((c.torque() - gravity()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(c.status().stale_input, 1u);
  EXPECT_EQ(c.status().rejected_non_finite, 0u);
}

TEST_F(Fixture, ContactReadingAgeIsFromItsStamp) {
  control::ContactReading r;
  r.in_contact = true;
  r.deflection_S = Vector3d(0, 0.004, 0);
  r.velocity_S = Vector3d(0, -0.01, 0);
  r.stamp_ns = 1'000'000'000;
  const control::HapticInput in = control::haptic_input(&r, 1'007'000'000);
  EXPECT_TRUE(in.in_contact);
  EXPECT_NEAR(in.age_s, 0.007, 1e-12);
  EXPECT_EQ(in.deflection_S, r.deflection_S);
  EXPECT_EQ(in.velocity_S, r.velocity_S);
  // Fresh and 4 mm deep at K = 400 N/m: 1.6 N through the controller.
  control::StiffnessController c(model, model.gravity_parameters(), params);
  c.update(q0(), qd, in, 0.001);
  EXPECT_NEAR(c.force_M().norm(), 1.6, 1e-9);
}

TEST_F(Fixture, AFutureStampDoesNotKeepAReadingFresh) {
  // Stamped an hour ahead (a remote clock ahead of ours, or a forged stamp), received 50 ms
  // ago with nothing since: stale by its receive time, so the haptic force fades.
  control::ContactReading r;
  r.in_contact = true;
  r.deflection_S = Vector3d(0, 0.004, 0);
  r.stamp_ns = 1'000'000'000 + 3600'000'000'000;
  r.received_age_s = 0.05;
  const control::HapticInput in = control::haptic_input(&r, 1'000'000'000);
  EXPECT_NEAR(in.age_s, 0.05, 1e-12);
  EXPECT_GT(in.age_s, params.input_deadline_s);
  control::StiffnessController c(model, model.gravity_parameters(), params);
  for (int i = 0; i < 200; ++i) c.update(q0(), qd, in, 0.001);  // 0.2 s: past fade_s
  EXPECT_EQ(c.force_M().norm(), 0.0);
  EXPECT_GT(c.status().stale_input, 0u);
  // A reading received just now but stamped 30 ms ago is as old as its stamp.
  r.stamp_ns = 1'000'000'000 - 30'000'000;
  r.received_age_s = 0.0005;
  EXPECT_NEAR(control::haptic_input(&r, 1'000'000'000).age_s, 0.03, 1e-12);
}

TEST(SamplePeriod, FromStampsWithNominalFallbacks) {
  EXPECT_DOUBLE_EQ(control::sample_period_s(5'000'000, 0, 0.001), 0.001);          // first sample
  EXPECT_NEAR(control::sample_period_s(5'000'000, 3'000'000, 0.001), 0.002, 1e-15);  // 2 ms later
  EXPECT_DOUBLE_EQ(control::sample_period_s(5'000'000, 5'000'000, 0.001), 0.001);  // repeated stamp
  EXPECT_DOUBLE_EQ(control::sample_period_s(5'000'000, 6'000'000, 0.001), 0.001);  // backwards
  EXPECT_DOUBLE_EQ(control::sample_period_s(300'000'000, 100'000'000, 0.001), 0.001);  // 0.2 s jump
}
