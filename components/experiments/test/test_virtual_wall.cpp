// The physics of the virtual wall (paper section 4, Table 1), in the lock-step simulation.
#include <palpate/base/data_path.hpp>
#include <palpate/experiments/virtual_wall.hpp>

#include <gtest/gtest.h>

using namespace palpate;

namespace {
robot::Model mtm() {
  return robot::Model::from_urdf_file(palpate::data_dir() + "/config/mtm.urdf", "MTMR_base", "MTMR_tool");
}
}  // namespace

TEST(VirtualWall, MoreDampingGivesLessOffshootAndTheWallStopsTheHandle) {
  const robot::Model model = mtm();
  const auto setup = experiments::WallSetup::paper_defaults(model);
  std::vector<experiments::WallMetrics> m;
  for (double B : {0.0, 5.0, 10.0}) m.push_back(experiments::wall_metrics(experiments::run_wall_lockstep(model, setup, 400, B), setup));
  EXPECT_GT(m[0].offshoot_pct, m[1].offshoot_pct);
  EXPECT_GT(m[1].offshoot_pct, m[2].offshoot_pct);
  for (const auto& r : m) {
    EXPECT_FALSE(std::isnan(r.contact_s)) << "the handle never reached the wall";
    // The hand aims 3 cm past the wall; K = 400 N/m against K_h = 200 N/m holds it at
    // K_h/(K + K_h) · 3 cm = 1 cm: the wall stops it, even with no damping.
    EXPECT_LT(r.max_penetration_m, setup.push_beyond * 0.8);
    EXPECT_NEAR(r.steady_state_error_m, setup.push_beyond * setup.hand.stiffness / (400 + setup.hand.stiffness), 0.001);
    EXPECT_LT(r.late_oscillation_m, 0.002);
  }
}

TEST(VirtualWall, LockStepIsReproducibleToTheBit) {
  const robot::Model model = mtm();
  const auto setup = experiments::WallSetup::paper_defaults(model);
  const auto a = experiments::run_wall_lockstep(model, setup, 400, 5);
  const auto b = experiments::run_wall_lockstep(model, setup, 400, 5);
  ASSERT_EQ(a.y_m.size(), b.y_m.size());
  for (size_t i = 0; i < a.y_m.size(); ++i) ASSERT_EQ(a.y_m[i], b.y_m[i]) << i;
}

TEST(VirtualWall, ViolatingThePassivityBoundShowsAsOscillation) {
  // Colgate & Schenkel: passive if b > K·T/2 + |B|. Take b as the hand's damping alone (the
  // arm's friction only adds to it): K < 2b/T = 5000 N/m at 500 Hz.
  const robot::Model model = mtm();
  const auto setup = experiments::WallSetup::paper_defaults(model);
  const double T = 1.0 / setup.rate_hz;
  const double K_bound = 2 * setup.hand.damping / T;
  const auto safe = experiments::wall_metrics(experiments::run_wall_lockstep(model, setup, 0.5 * K_bound, 0), setup);
  const auto violating = experiments::wall_metrics(experiments::run_wall_lockstep(model, setup, 10 * K_bound, 0), setup);
  std::printf("K bound %.0f N/m: late peak-to-peak %.5f m at K = %.0f, %.5f m at K = %.0f\n", K_bound,
              safe.late_oscillation_m, 0.5 * K_bound, violating.late_oscillation_m, 10 * K_bound);
  EXPECT_LT(safe.late_oscillation_m, 1e-4);
  EXPECT_GT(violating.late_oscillation_m, 10 * safe.late_oscillation_m);
  EXPECT_GT(violating.late_oscillation_m, 5e-4);
}
