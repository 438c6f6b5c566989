// ViewModel: markers, transforms and page JSON from known inputs.
#include <palpate/view/view_model.hpp>

#include <palpate/framework/pose_msgs.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

using namespace palpate;
using namespace palpate::view;

namespace {
ContactState contact_at(const Eigen::Vector3d& tip, const Eigen::Vector3d& proxy, const Eigen::Vector3d& n,
                        double r_m, bool in_contact) {
  ContactState c;
  c.header().frame_id("PSM1_base");
  c.in_contact(in_contact);
  c.strategy("proxy");
  c.spr_radius(r_m);
  set_xyz(c.tool_tip(), tip);
  set_xyz(c.proxy(), proxy);
  set_xyz(c.normal(), n);
  set_xyz(c.deflection(), proxy - tip);
  c.penetration_depth((proxy - tip).norm());
  return c;
}

Scene two_part_scene() {
  Scene s;
  s.header().frame_id("PSM1_base");
  s.revision(7);
  for (int k = 0; k < 2; ++k) {
    palpate_msgs::msg::dds_::SceneMesh_ part;
    part.id(k == 0 ? "organ" : "rib");
    Eigen::Isometry3d X_SK = Eigen::Isometry3d::Identity();
    X_SK.translation() = Eigen::Vector3d(0.01 * k, 0, 0);
    to_msg(X_SK, part.pose());
    to_msg({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}, {{0, 1, 2}, {1, 3, 2}}, part.mesh());
    s.meshes().push_back(part);
  }
  return s;
}
}  // namespace

TEST(ViewModel, ForceArrowStartsAtTheTipAlongRsmTimesTheHapticForce) {
  ViewSettings settings;
  settings.force_scale_m_per_N = 0.01;
  settings.R_SM = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  ViewModel model(settings);
  ASSERT_TRUE(model.set_contact(contact_at({0.1, 0.2, 0.3}, {0.1, 0.2, 0.305}, {0, 0, 1}, 0.015, true)));
  WrenchStamped w;
  set_xyz(w.wrench().force(), {2, 0, 0});  // in M: x; in S (90° about z): y
  ASSERT_TRUE(model.set_haptic_wrench(w));
  MarkerArray out;
  model.contact_markers(123, out);
  ASSERT_EQ(out.markers().size(), 5u);
  const auto& force = out.markers()[kForce];
  EXPECT_EQ(force.type(), 0);  // ARROW
  EXPECT_EQ(force.header().frame_id(), "PSM1_base");
  ASSERT_EQ(force.points().size(), 2u);
  EXPECT_TRUE(get_xyz(force.points()[0]).isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  EXPECT_TRUE(get_xyz(force.points()[1]).isApprox(Eigen::Vector3d(0.1, 0.22, 0.3), 1e-9));
  const auto& spr = out.markers()[kSpr];
  EXPECT_EQ(spr.type(), 2);  // SPHERE
  EXPECT_DOUBLE_EQ(spr.scale().x(), 0.03);  // diameter = 2 r
  EXPECT_TRUE(get_xyz(out.markers()[kProxy].pose().position()).isApprox(Eigen::Vector3d(0.1, 0.2, 0.305)));
  const auto& normal = out.markers()[kNormal];
  EXPECT_TRUE((get_xyz(normal.points()[1]) - get_xyz(normal.points()[0])).normalized().isApprox(Eigen::Vector3d::UnitZ()));
}

TEST(ViewModel, NoContactMeansNoMarkersAndNonFiniteInputIsRefused) {
  ViewModel model(ViewSettings{});
  MarkerArray out;
  model.contact_markers(0, out);
  EXPECT_TRUE(out.markers().empty());
  EXPECT_FALSE(model.set_contact(contact_at({NAN, 0, 0}, {0, 0, 0}, {0, 0, 1}, 0.015, true)));
  EXPECT_FALSE(model.has_contact());
  WrenchStamped w;
  set_xyz(w.wrench().force(), {INFINITY, 0, 0});
  EXPECT_FALSE(model.set_haptic_wrench(w));
  EXPECT_TRUE(model.force_S().isZero());
  Scene bad = two_part_scene();
  bad.meshes()[1].mesh().triangles()[0].vertex_indices({0, 1, 9});  // past the 4 vertices
  EXPECT_FALSE(model.set_scene(bad));
  EXPECT_FALSE(model.has_scene());
}

TEST(ViewModel, ANonFiniteStatusFigureReachesThePageAsZero) {
  ViewModel model(ViewSettings{});
  ComponentStatus st;
  st.name("odd");
  st.rate_measured_hz(NAN);
  st.latency_p99_s(INFINITY);
  model.set_status(st);
  const nlohmann::json j = nlohmann::json::parse(model.state_json(1));
  EXPECT_EQ(j["statuses"][0]["rate_hz"], 0.0);  // a number, not null
  EXPECT_EQ(j["statuses"][0]["latency_p99_s"], 0.0);
}

TEST(ViewModel, SceneMarkersAreTriangleListsInTheirPoses) {
  ViewModel model(ViewSettings{});
  ASSERT_TRUE(model.set_scene(two_part_scene()));
  MarkerArray out;
  model.scene_markers(5, out);
  ASSERT_EQ(out.markers().size(), 3u);
  EXPECT_EQ(out.markers()[0].action(), 3);  // DELETEALL first: removed parts disappear
  for (int k = 1; k <= 2; ++k) {
    const auto& m = out.markers()[k];
    EXPECT_EQ(m.type(), 11);  // TRIANGLE_LIST
    ASSERT_EQ(m.points().size(), 6u);
    EXPECT_TRUE(get_xyz(m.points()[4]).isApprox(Eigen::Vector3d(1, 1, 0)));  // triangle 1, vertex 3
    EXPECT_DOUBLE_EQ(m.pose().position().x(), 0.01 * (k - 1));
  }
  const nlohmann::json j = nlohmann::json::parse(model.scene_json());
  EXPECT_EQ(j["revision"], 7);
  ASSERT_EQ(j["meshes"].size(), 2u);
  EXPECT_EQ(j["meshes"][1]["id"], "rib");
  EXPECT_EQ(j["meshes"][1]["triangles"].size(), 6u);
  EXPECT_EQ(j["meshes"][1]["vertices"].size(), 12u);
}

TEST(ViewModel, TransformsChainWorldToTipAndHandle) {
  ViewModel model(ViewSettings{});
  TFMessage tf;
  model.transforms(1, tf);
  ASSERT_EQ(tf.transforms().size(), 2u);  // world → S and world → M before any pose
  PoseStamped X_ST;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.01, 0.02, -0.1);
  to_msg(X, X_ST.pose());
  ASSERT_TRUE(model.set_psm_pose(X_ST));
  ASSERT_TRUE(model.set_mtm_pose(X_ST));
  model.transforms(2, tf);
  ASSERT_EQ(tf.transforms().size(), 4u);
  EXPECT_EQ(tf.transforms()[1].header().frame_id(), "PSM1_base");
  EXPECT_EQ(tf.transforms()[1].child_frame_id(), "PSM1_tip");
  EXPECT_DOUBLE_EQ(tf.transforms()[1].transform().translation().z(), -0.1);
  EXPECT_EQ(tf.transforms()[3].child_frame_id(), "MTMR_handle");
}

TEST(ViewModel, StateJsonCarriesContactForceLatencyAndStatuses) {
  ViewModel model(ViewSettings{});
  ASSERT_TRUE(model.set_contact(contact_at({0, 0, 0}, {0, 0, 0.002}, {0, 0, 1}, 0.015, true)));
  WrenchStamped w;
  set_xyz(w.wrench().force(), {0, 0, 0.8});
  model.set_haptic_wrench(w);
  ComponentStatus st;
  st.name("mtm_control");
  st.state("ACTIVE");
  st.latency_median_s(0.0013);
  model.set_status(st);
  const nlohmann::json j = nlohmann::json::parse(model.state_json(42));
  EXPECT_EQ(j["t_ns"], 42);
  EXPECT_TRUE(j["contact"]["in_contact"].get<bool>());
  EXPECT_NEAR(j["contact"]["penetration_m"].get<double>(), 0.002, 1e-12);
  EXPECT_NEAR(j["force_N"].get<double>(), 0.8, 1e-12);
  EXPECT_NEAR(j["latency_s"].get<double>(), 0.0013, 1e-12);
  ASSERT_EQ(j["statuses"].size(), 1u);
  EXPECT_EQ(j["statuses"][0]["state"], "ACTIVE");
}
