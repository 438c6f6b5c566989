// ShaftQuery: spheres along the PSM shaft, and the lever that maps their contact to the tip.
#include <palpate/collision/shaft_query.hpp>
#include <palpate/geometry/test_surfaces.hpp>

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace palpate::collision;
using Eigen::Vector3d;

namespace {
// The "rib": a 20 mm box whose face x = 5 mm runs beside a vertical shaft (the RCM at the
// origin, the shaft along −z), from z = −70 to −90 mm.
SceneModel rib() { return SceneModel(palpate::geometry::fixtures::cube(0.01, Vector3d(0.015, 0, -0.08))); }
ShaftOptions row() {
  ShaftOptions o;
  o.spheres = 12;
  o.radius = 0.006;
  o.spacing = 0.01;
  o.from_wrist = 0.01;
  return o;
}
const double kJaw_m = 0.009;  // wrist to tip
}  // namespace

TEST(ShaftLever, ItIsWhatMovingTheWristDoesToAPointOfTheShaft) {
  // Virtual work: the lever J maps the wrist's motion to a material point's, so Jᵀ maps the
  // point's force to the tip. Checked against finite differences of the geometry itself.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3d p_W(0.05 * U(rng), 0.05 * U(rng), -0.08 - 0.05 * std::abs(U(rng)));
    const double d = 0.06 * std::abs(U(rng));  // the point's distance from the wrist, on the shaft
    const auto point = [&](const Vector3d& w) { return Vector3d((w.norm() - d) * w.normalized()); };
    const Vector3d delta = 1e-7 * Vector3d(U(rng), U(rng), U(rng));
    const Vector3d moved = point(p_W + delta) - point(p_W);
    const Eigen::Matrix3d J = shaft_lever(p_W, p_W.norm() - d);
    EXPECT_LT((moved - J * delta).norm(), 1e-3 * delta.norm()) << trial;
    EXPECT_LT((J - J.transpose()).norm(), 1e-12);  // so Jᵀ F = J F
  }
  // The ends: at the wrist the whole force, at the RCM only its axial part.
  const Vector3d p_W(0.03, 0, -0.1);
  EXPECT_LT((shaft_lever(p_W, p_W.norm()) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  const Vector3d u = p_W.normalized();
  EXPECT_LT((shaft_lever(p_W, 0) - u * u.transpose()).norm(), 1e-12);
  // Halfway: a lateral force counts half, an axial one whole.
  const Vector3d lateral = u.cross(Vector3d::UnitY()).normalized();
  EXPECT_NEAR((shaft_lever(p_W, p_W.norm() / 2) * lateral).norm(), 0.5, 1e-12);
  EXPECT_NEAR((shaft_lever(p_W, p_W.norm() / 2) * u - u).norm(), 0.0, 1e-12);
}

TEST(ShaftQuery, SpheresLieOnTheShaftAndNoneIsPastTheRcm) {
  const SceneModel scene = rib();
  ShaftQuery q(scene, row());
  const Vector3d p_W(0.02, 0.01, -0.05);  // |p_W| = 55 mm: 5 spheres inside, 7 past the RCM
  q.query(p_W, Vector3d::Zero());
  int active = 0;
  for (const ShaftSphere& s : q.spheres()) {
    if (!s.active) {
      EXPECT_LE(s.r, 0);
      continue;
    }
    ++active;
    EXPECT_GT(s.r, 0);
    EXPECT_LT(s.p_SoK_S.cross(p_W).norm(), 1e-12);  // on the RCM-wrist line
    EXPECT_GT(s.p_SoK_S.dot(p_W), 0);                // between the RCM and the wrist
  }
  EXPECT_EQ(active, 5);
  EXPECT_NEAR(q.spheres()[0].r, p_W.norm() - 0.01, 1e-12);
  EXPECT_NEAR(q.spheres()[1].r, p_W.norm() - 0.02, 1e-12);
  // A tool retracted to the RCM: no shaft inside, no contact, nothing non-finite.
  EXPECT_FALSE(q.query(Vector3d::Zero(), Vector3d::Zero()).in_contact);
  EXPECT_FALSE(q.query(Vector3d(NAN, 0, 0), Vector3d::Zero()).in_contact);
}

TEST(ShaftQuery, TheShaftAgainstTheRibPushesAwayFromItWhereTheTipAloneFeelsNothing) {
  // The test, at the core: the tool moves towards the rib with the tip in free space
  // below it; the shaft presses the rib's face. The tip's SPR (15 mm, proxy) finds nothing on
  // the whole path; the shaft's row gives a force pointing away from the rib (−x), growing as
  // the shaft presses harder.
  const SceneModel scene = rib();
  SprQuery tip_only(scene, 0.015, Strategy::proxy);
  ShaftQuery shaft(scene, row());
  double last_push = 0;
  int tip_contacts = 0, shaft_contacts = 0;
  for (int i = 0; i <= 60; ++i) {
    const Vector3d p_W(-0.01 + 0.00025 * i, 0, -0.12);  // the wrist, to x = +5 mm
    const Vector3d p_T = p_W + kJaw_m * p_W.normalized();
    const Vector3d v(0.01, 0, 0);
    tip_contacts += tip_only.query(p_T, v).in_contact;
    const ShaftResult& r = shaft.query(p_W, v);
    if (!r.in_contact) continue;
    ++shaft_contacts;
    const Vector3d& d = r.deflection_at_tip_S;
    EXPECT_LT(d.x(), 0) << i;                                   // away from the rib
    EXPECT_LT(std::abs(d.y()), 1e-9) << i;
    EXPECT_LT(std::abs(d.z()), 0.2 * std::abs(d.x())) << i;     // mostly lateral: the shaft is near vertical
    EXPECT_GE(-d.x(), last_push - 1e-9) << i;                   // pressing harder, never less
    last_push = -d.x();
    EXPECT_GT(r.velocity_at_tip_S.x(), 0) << i;                 // moving into the rib: ẋ against n
  }
  EXPECT_EQ(tip_contacts, 0) << "the tip was meant to stay in free space";
  EXPECT_GT(shaft_contacts, 10);
  // At the end the wrist is at x = 5 mm: spheres 2-4 (r = 90, 80, 70 mm) overlap the face by
  // about r/L·5 mm + 6 mm − 5 mm each; felt at the tip through r/L < 1.
  const ShaftResult& end = shaft.query(Vector3d(0.005, 0, -0.12), Vector3d::Zero());
  EXPECT_EQ(end.touching, 3);
  EXPECT_GT(-end.deflection_at_tip_S.x(), 0.003);
  EXPECT_LT(-end.deflection_at_tip_S.x(), 3 * 0.006);  // less than three whole spheres' worth
}

TEST(ShaftQuery, ConstructionChecksItsOptionsAndQueriesDoNotAllocate) {
  const SceneModel scene = rib();
  ShaftOptions bad = row();
  bad.radius = 0;
  EXPECT_THROW(ShaftQuery(scene, bad), std::invalid_argument);
  bad = row();
  bad.spheres = 1000;
  EXPECT_THROW(ShaftQuery(scene, bad), std::invalid_argument);
  ShaftQuery q(scene, row());
  size_t allocations = 0, touching = 0;
  {
    palpate::test::CountAllocations counter;
    for (int i = 0; i < 2000; ++i) touching += q.query(Vector3d(-0.01 + 0.0075 * (i % 3), 0, -0.12), Vector3d(0.01, 0, 0)).touching;
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(touching, 0u);
}
