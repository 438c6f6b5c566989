// perception → collision over loopback DDS: an organized PointCloud2 of a plane becomes a
// SceneMesh the collision component uses (contact depth and normal as the plane's);
// malformed clouds of each kind are rejected, counted and named, and the pipeline keeps
// going with the next good cloud.
#include <palpate/framework/component.hpp>
#include <palpate/msgs.hpp>
#include <palpate/perception/point_cloud.hpp>
#include <palpate/framework/stamp.hpp>

#include "component_test.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

using namespace palpate;
using PointCloud2 = sensor_msgs::msg::dds_::PointCloud2_;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
using ContactState = palpate_msgs::msg::dds_::ContactState_;

namespace {
std::shared_ptr<dds::Participant> participant() { return test::participant(69); }  // this test's own domain
std::shared_ptr<dds::QosConfig> qos() { return test::repo_qos(); }
std::unique_ptr<Component> make(const std::string& type, const std::string& params, const std::map<std::string, std::string>& remap) {
  return test::start(test::context(participant(), type, params, remap));
}
/// A depth camera's organized cloud (w × h, 1 mm pixels at the plane) of a plane at depth z_C.
PointCloud2 plane_cloud(float depth, uint32_t w = 80, uint32_t h = 60) {
  PointCloud2 c;
  c.header().frame_id("camera");
  set_time(c.header().stamp(), dds::now_ns());
  perception::set_float32_layout(c, {"x", "y", "z", "intensity"}, w, h);
  for (uint32_t r = 0; r < h; ++r)
    for (uint32_t i = 0; i < w; ++i) {
      const float p[4] = {(i - w / 2.0f) * 0.001f, (r - h / 2.0f) * 0.001f, depth, 1.0f};
      std::memcpy(c.data().data() + 16 * (r * w + i), p, 16);
    }
  c.is_dense(true);
  return c;
}
}  // namespace

TEST(PerceptionComponent, CloudsBecomeTheCollisionMeshAndBadCloudsAreRejected) {
  // Camera 0.5 m above the scene origin looking down (roll π: its z axis along −z of S).
  auto perception = make("palpate::Perception", "{sensor_xyz: [0, 0, 0.5], sensor_rpy: [3.141592653589793, 0, 0]}",
                         {{"cloud", "/PC1/points"}, {"scene_mesh", "/PC1/scene_mesh"}});
  auto collision = make("palpate::Collision", "{scene: '', strategy: nearest}",
                        {{"psm_cp", "/PC1/psm_cp"}, {"psm_cv", "/PC1/psm_cv"}, {"scene_mesh", "/PC1/scene_mesh"},
                         {"contact", "/PC1/contact"}, {"scene", "/PC1/scene"}});
  dds::Publisher<PointCloud2> cloud(*participant(), "/PC1/points", qos()->profile("sensor_data"));
  dds::Publisher<PoseStamped> pose(*participant(), "/PC1/psm_cp", qos()->profile("loop"));
  dds::Subscription<ContactState> contact(*participant(), "/PC1/contact", qos()->profile("loop"));
  PoseStamped p;
  p.pose().position().z(0.010);  // SPR centre 10 mm above the plane z = 0 of S
  p.pose().orientation().w(1);
  const auto until = [&](auto pred) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < end) {
      set_time(p.header().stamp(), dds::now_ns());
      pose.publish(p);
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
      const auto c = contact.latest();
      if (c.sample && pred(*c.sample)) return true;
    }
    return false;
  };
  const auto wait_matched = [&] {
    for (int i = 0; i < 500 && cloud.matched() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  };
  wait_matched();
  cloud.publish(plane_cloud(0.5f));
  ASSERT_TRUE(until([](const ContactState& c) { return c.in_contact() && std::abs(c.penetration_depth() - 0.005) < 1e-5; }))
      << perception->figures().last_error << " / " << collision->figures().last_error;
  EXPECT_NEAR(contact.latest().sample->normal().z(), 1.0, 1e-5) << "the sensed surface faces the camera";

  // Malformed clouds: each rejected with its reason, the pipeline stays up.
  PointCloud2 no_z = plane_cloud(0.4f);
  no_z.fields().erase(no_z.fields().begin() + 2);
  PointCloud2 short_data = plane_cloud(0.4f);
  short_data.data().resize(short_data.data().size() - 5);
  PointCloud2 big_endian = plane_cloud(0.4f);
  big_endian.is_bigendian(true);
  PointCloud2 bad_step = plane_cloud(0.4f);
  bad_step.row_step(8);
  PointCloud2 empty = plane_cloud(0.4f);
  empty.width(0);
  empty.data().clear();
  int sent = 0;
  for (const PointCloud2* bad : {&no_z, &short_data, &big_endian, &bad_step, &empty}) {
    cloud.publish(*bad);
    ++sent;
    const std::string want = "rejected " + std::to_string(sent) + " cloud(s)";
    ASSERT_TRUE(until([&](const ContactState&) { return perception->figures().last_error.find(want) != std::string::npos; }))
        << perception->figures().last_error;
  }
  const std::string e = perception->figures().last_error;
  EXPECT_NE(e.find("no points"), std::string::npos) << e;
  EXPECT_NEAR(contact.latest().sample->penetration_depth(), 0.005, 1e-5) << "no bad cloud changed the mesh";
  EXPECT_EQ(perception->state(), LifecycleState::active);

  cloud.publish(plane_cloud(0.502f));  // the surface 2 mm lower
  ASSERT_TRUE(until([](const ContactState& c) { return std::abs(c.penetration_depth() - 0.003) < 1e-5; }))
      << perception->figures().last_error;
  EXPECT_NE(perception->figures().last_error.find("triangles"), std::string::npos);
  perception->deactivate();
  collision->deactivate();
}
