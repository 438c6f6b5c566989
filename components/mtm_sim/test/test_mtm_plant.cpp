#include <palpate/base/data_path.hpp>
#include <palpate/sim/mtm_plant.hpp>

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

#include <cstdio>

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
