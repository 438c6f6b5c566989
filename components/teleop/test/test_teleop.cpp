#include <palpate/teleop/teleop.hpp>

#include <gtest/gtest.h>

using namespace palpate::teleop;
using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {
Isometry3d pose(const Vector3d& p, double angle, const Vector3d& axis) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  X.translation() = p;
  return X;
}
}  // namespace

TEST(Teleop, StartsWithoutAJumpAndScalesTranslation) {
  TeleopParams p;
  p.R_SM = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix();
  Teleop t(p);
  const Isometry3d X_MH0 = pose(Vector3d(0.0, -0.35, -0.05), 0.3, Vector3d(1, 2, 3));
  const Isometry3d X_ST0 = pose(Vector3d(0.01, 0.02, -0.12), -0.7, Vector3d(0, 1, 1));
  t.engage(X_MH0, X_ST0);
  EXPECT_TRUE(t.command(X_MH0).isApprox(X_ST0, 1e-12));
  // The hand moves 5 cm along x_M: the tool moves 1 cm along R_SM·x_M = y_S.
  Isometry3d X_MH = X_MH0;
  X_MH.translation() += Vector3d(0.05, 0, 0);
  const Isometry3d cmd = t.command(X_MH);
  EXPECT_LT((cmd.translation() - (X_ST0.translation() + Vector3d(0, 0.01, 0))).norm(), 1e-12);
  // A hand rotation R about its base frame rotates the tool by R_SM R R_SMᵀ.
  Isometry3d X_MH_rot = X_MH0;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2, Vector3d::UnitX()).toRotationMatrix();
  X_MH_rot.linear() = R * X_MH0.linear();
  const Eigen::Matrix3d expected = p.R_SM * R * p.R_SM.transpose() * X_ST0.linear();
  EXPECT_LT((t.command(X_MH_rot).linear() - expected).norm(), 1e-12);
}

TEST(Teleop, ClutchHoldsAndReanchorsWithoutAJump) {
  Teleop t(TeleopParams{});
  const Isometry3d X_MH0 = pose(Vector3d(0, -0.35, 0), 0, Vector3d::UnitX());
  const Isometry3d X_ST0 = pose(Vector3d(0, 0, -0.1), 0, Vector3d::UnitX());
  t.engage(X_MH0, X_ST0);
  Isometry3d X_MH = X_MH0;
  X_MH.translation().x() += 0.05;
  const Isometry3d before = t.command(X_MH);
  t.disengage();  // clutch pressed: the hand repositions, the tool holds
  X_MH.translation().x() += 0.10;
  EXPECT_TRUE(t.command(X_MH).isApprox(before, 1e-12));
  t.engage(X_MH, before);  // released: re-anchored where both are
  EXPECT_TRUE(t.command(X_MH).isApprox(before, 1e-12));
  X_MH.translation().x() += 0.05;
  EXPECT_NEAR(t.command(X_MH).translation().x() - before.translation().x(), 0.01, 1e-12);
}

TEST(Teleop, StepDecidesClutchAndEngagement) {
  Teleop t(TeleopParams{});
  const Isometry3d X_MH0 = pose(Vector3d(0.0, -0.35, -0.05), 0.1, Vector3d(0, 0, 1));
  const Isometry3d X_ST0 = pose(Vector3d(0.0, 0.0, -0.12), 0.2, Vector3d(1, 0, 0));
  // No PSM pose yet: nothing is commanded, nothing engaged.
  EXPECT_EQ(t.step(X_MH0, false, nullptr), Step::waiting_for_psm);
  EXPECT_FALSE(t.following());
  // The PSM pose arrives: engage there, the first command is the PSM's own pose (no jump).
  EXPECT_EQ(t.step(X_MH0, false, &X_ST0), Step::command);
  EXPECT_TRUE(t.following());
  EXPECT_TRUE(t.last_command().isApprox(X_ST0, 1e-12));
  // Following: the PSM pose is not needed any more.
  Isometry3d X_MH = X_MH0;
  X_MH.translation() += Vector3d(0.05, 0, 0);
  EXPECT_EQ(t.step(X_MH, false, nullptr), Step::command);
  EXPECT_NEAR(t.last_command().translation().x() - X_ST0.translation().x(), 0.01, 1e-12);
  // Clutch pressed: no command, disengaged, whatever the poses.
  X_MH.translation() += Vector3d(0.05, 0, 0);
  EXPECT_EQ(t.step(X_MH, true, &X_ST0), Step::clutched);
  EXPECT_FALSE(t.following());
  // Released with the PSM where it held: re-anchored there, so the clutched 5 cm do not show.
  const Isometry3d X_ST_held = pose(Vector3d(0.01, 0.0, -0.12), 0.2, Vector3d(1, 0, 0));
  EXPECT_EQ(t.step(X_MH, false, &X_ST_held), Step::command);
  EXPECT_TRUE(t.last_command().isApprox(X_ST_held, 1e-12));
}

TEST(Teleop, PedalPressedOnlyForButtonZeroOne) {
  EXPECT_FALSE(pedal_pressed({}));
  EXPECT_FALSE(pedal_pressed({0}));
  EXPECT_TRUE(pedal_pressed({1}));
  EXPECT_TRUE(pedal_pressed({1, 0}));
  EXPECT_FALSE(pedal_pressed({2}));
}
