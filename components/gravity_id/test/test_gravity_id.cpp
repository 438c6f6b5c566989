// Identification against known plants: exact recovery without unmodeled effects, an honest
// non-zero prediction error with them, and the calibration procedure on the simulated MTM.
#include <palpate/base/data_path.hpp>
#include <palpate/gravity_id/gravity_id.hpp>
#include <palpate/sim/mtm_plant.hpp>

#include <gtest/gtest.h>

#include <cstdio>

using namespace palpate;
using Eigen::VectorXd;

namespace {
robot::Model mtm() {
  return robot::Model::from_urdf_file(palpate::data_dir() + "/config/mtm.urdf", "MTMR_base", "MTMR_tool");
}

std::vector<gravity_id::Sample> exact_samples(const robot::Model& m, const std::vector<VectorXd>& qs) {
  robot::Data d(m);
  std::vector<gravity_id::Sample> out;
  for (const auto& q : qs) {
    robot::gravity(m, d, q);
    out.push_back({q, d.g});
  }
  return out;
}

/// The simulated MTM, in lock step, behind the calibration's ArmInterface.
struct SimArm {
  explicit SimArm(const robot::Model& m, const sim::MtmPlantParams& p) : plant(m, p), servo(sim::JointServo::dvrk_mtm()) {
    target = VectorXd::Zero(7);
    plant.reset(target, VectorXd::Zero(7));
    arm.servo_jp = [this](const VectorXd& q) { target = q; };
    arm.measured_js = [this](VectorXd& q, VectorXd& qd, VectorXd& e) {
      q = plant.q();
      qd = plant.qd();
      e = plant.effort();
      return true;
    };
    arm.wait = [this](double s) {
      plant.advance(servo.torque(target, plant.q(), plant.qd()), Eigen::Vector3d::Zero(), s);
    };
  }
  sim::MtmPlant plant;
  sim::JointServo servo;
  VectorXd target;
  gravity_id::ArmInterface arm;
};
}  // namespace

TEST(GravityId, RecoversARigidBodyPlantExactly) {
  const robot::Model model = mtm();
  const auto fit_set = exact_samples(model, gravity_id::calibration_configurations(model, 40, 1));
  const auto held = exact_samples(model, gravity_id::calibration_configurations(model, 20, 2));
  const gravity_id::Fit fit = gravity_id::identify(model, fit_set, held);
  EXPECT_LT(fit.prediction_max.maxCoeff(), 1e-9) << fit.prediction_max.transpose();
  EXPECT_LT(fit.fit_rms.maxCoeff(), 1e-9);
  EXPECT_LT(fit.base_columns.size(), static_cast<size_t>(fit.pi.size())) << "some parameters are not identifiable";
  EXPECT_GT(fit.base_columns.size(), 5u);
  EXPECT_TRUE(std::isfinite(fit.condition_number));
  // The identified model predicts the true G at arbitrary configurations.
  robot::Data d(model);
  for (const auto& q : gravity_id::calibration_configurations(model, 10, 3)) {
    robot::gravity(model, d, q);
    const VectorXd g = d.g;
    EXPECT_LT((gravity_id::predict(model, d, fit.pi, q) - g).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(GravityId, CalibrationOnTheSimulatedMtmShowsTheUnmodeledEffects) {
  const robot::Model model = mtm();
  const auto configs = gravity_id::calibration_configurations(model, 30, 11, 0.15);
  const auto held_configs = gravity_id::calibration_configurations(model, 10, 12, 0.15);
  gravity_id::CalibrationOptions opts;

  // Without the unmodeled effects, the procedure itself (PD holding, settle, average) is exact
  // up to the settling criterion.
  sim::MtmPlantParams rigid = sim::MtmPlantParams::defaults(7);
  rigid.unmodeled_effects = false;
  SimArm arm_rigid(model, rigid);
  size_t skipped = 0;
  const auto fit_rigid_set = gravity_id::calibrate(arm_rigid.arm, configs, opts, &skipped);
  const auto held_rigid = gravity_id::calibrate(arm_rigid.arm, held_configs, opts, nullptr);
  ASSERT_GE(fit_rigid_set.size(), 25u) << skipped << " skipped";
  const gravity_id::Fit rigid_fit = gravity_id::identify(model, fit_rigid_set, held_rigid);

  // With them (wrist spring, cable residuals), the regressor cannot explain everything.
  SimArm arm_real(model, sim::MtmPlantParams::defaults(7));
  const auto fit_set = gravity_id::calibrate(arm_real.arm, configs, opts, &skipped);
  const auto held = gravity_id::calibrate(arm_real.arm, held_configs, opts, nullptr);
  ASSERT_GE(fit_set.size(), 25u);
  const gravity_id::Fit fit = gravity_id::identify(model, fit_set, held);

  std::printf("rigid plant:  prediction max per joint [N·m]:");
  for (int i = 0; i < 7; ++i) std::printf(" %.4f", rigid_fit.prediction_max(i));
  std::printf("\nwith spring + cables:                         ");
  for (int i = 0; i < 7; ++i) std::printf(" %.4f", fit.prediction_max(i));
  std::printf("\ncondition number %.1f, %zu base parameters:", fit.condition_number, fit.base_columns.size());
  for (int c : fit.base_columns) std::printf(" %d", c);
  std::printf("\n");

  // The rigid case is limited by settling and by Coulomb friction: with the plant's tanh 2 mrad/s
  // wide (it holds the arm below breakaway, as a real MTM's friction does), a PD-held pose
  // settles with part of f_c (0.05 N·m on joint 2) in its torque — 0.011 N·m measured; it
  // was < 0.01 with a 20 mrad/s tanh, under which the arm also crept away uncompensated.
  EXPECT_LT(rigid_fit.prediction_max.maxCoeff(), 0.02);
  // The wrist-pitch spring (0.03 N·m/rad over ±1.5 rad) and cable residuals show up.
  EXPECT_GT(fit.prediction_max.maxCoeff(), 3 * rigid_fit.prediction_max.maxCoeff());
  EXPECT_GT(fit.prediction_rms(4), 0.005);
  // … but gravity is still largely explained: what remains is the size of those effects.
  EXPECT_LT(fit.prediction_max.maxCoeff(), 0.5);
}

TEST(GravityId, ParameterFileRoundTripsAndRejectsBadFiles) {
  const robot::Model model = mtm();
  const auto set = exact_samples(model, gravity_id::calibration_configurations(model, 30, 4));
  const gravity_id::Fit fit = gravity_id::identify(model, set, set);
  const std::string path = testing::TempDir() + "/gravity.yaml";
  gravity_id::write_yaml(path, model, fit, "test");
  const VectorXd pi = gravity_id::read_parameters(path, model);
  EXPECT_LT((pi - fit.pi).cwiseAbs().maxCoeff(), 1e-12 * (1 + fit.pi.cwiseAbs().maxCoeff()));
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("parameters: [1, 2, 3]\n", f);
    std::fclose(f);
  }
  EXPECT_THROW(gravity_id::read_parameters(path, model), std::runtime_error);
  EXPECT_THROW(gravity_id::read_parameters("/nonexistent.yaml", model), std::runtime_error);
  EXPECT_THROW(gravity_id::identify(model, {}, {}), std::invalid_argument);
}
