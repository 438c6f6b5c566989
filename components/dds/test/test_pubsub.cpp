// In-process publish/subscribe through each backend: callbacks, the latest-value box,
// incompatible-QoS reporting, discovery. Each test uses its own domain.
#include <palpate/dds/participant.hpp>
#include <palpate/msgs.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

using namespace palpate::dds;
using JointState = sensor_msgs::msg::dds_::JointState_;

namespace {
template <class P>
bool wait_for(P pred, double timeout_s = 10) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

class Backends : public ::testing::TestWithParam<std::tuple<Backend, int>> {
 protected:
  std::shared_ptr<Participant> make(const std::string& name) {
    ParticipantOptions o;
    o.backend = std::get<0>(GetParam());
    o.domain_id = std::get<1>(GetParam());
    o.name = name;
    return Participant::create(o);
  }
};
}  // namespace

TEST_P(Backends, CallbackAndLatestValue) {
  auto p = make("pubsub");
  Publisher<JointState> pub(*p, "/t/js", ros2_default());
  std::atomic<int> calls{0};
  Subscription<JointState> sub(*p, "/t/js", ros2_default(),
                               [&](const JointState&, const SampleInfo&) { ++calls; });
  EXPECT_EQ(sub.latest().sample, nullptr);
  EXPECT_TRUE(std::isinf(sub.latest().age_s()));
  ASSERT_TRUE(wait_for([&] { return pub.matched() > 0 && sub.matched() > 0; }));
  JointState js;
  for (int i = 1; i <= 5; ++i) {
    js.position({double(i), 2.0 * i});
    ASSERT_TRUE(pub.publish(js));
  }
  ASSERT_TRUE(wait_for([&] { return calls.load() == 5; }));
  Latest<JointState> l = sub.latest();
  ASSERT_NE(l.sample, nullptr);
  EXPECT_TRUE(l.fresh);
  EXPECT_EQ(l.sample->position(), (std::vector<double>{5.0, 10.0}));
  EXPECT_GE(l.age_s(), 0);
  EXPECT_LT(l.age_s(), 10);
  EXPECT_FALSE(sub.latest().fresh);  // nothing new since
  EXPECT_EQ(sub.status().received, 5u);
  EXPECT_EQ(sub.status().malformed, 0u);
}

TEST_P(Backends, IncompatibleQosIsReportedByPolicyName) {
  auto p = make("incompatible");
  QosProfile best = ros2_sensor_data();
  QosProfile reliable = ros2_default();
  Publisher<JointState> pub(*p, "/t/incompatible", best);
  Subscription<JointState> sub(*p, "/t/incompatible", reliable);
  ASSERT_TRUE(wait_for([&] { return sub.status().incompatible_qos > 0; }))
      << "a best-effort writer and a reliable reader must be reported";
  EXPECT_EQ(sub.status().last_incompatible_policy, "RELIABILITY");
  EXPECT_TRUE(wait_for([&] { return pub.status().incompatible_qos > 0; }));
  EXPECT_EQ(pub.status().last_incompatible_policy, "RELIABILITY");
  EXPECT_EQ(sub.matched(), 0);
}

TEST_P(Backends, DiscoveryListsEndpointsWithTypesAndQos) {
  auto a = make("disc_a");
  auto b = make("disc_b");
  Publisher<JointState> pub(*a, "/t/discovered", ros2_sensor_data());
  ASSERT_TRUE(wait_for([&] {
    for (const auto& e : b->endpoints())
      if (e.topic == "/t/discovered" && e.kind == EndpointInfo::Kind::writer && !e.local) return true;
    return false;
  }));
  for (const auto& e : b->endpoints()) {
    if (e.topic != "/t/discovered") continue;
    EXPECT_EQ(e.dds_topic, "rt/t/discovered");
    EXPECT_EQ(e.type_name, "sensor_msgs::msg::dds_::JointState_");
    EXPECT_EQ(e.qos.reliability, Reliability::best_effort);
    EXPECT_FALSE(e.vendor.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(, Backends,
                         ::testing::Values(std::make_tuple(Backend::fast_dds, 61),
                                           std::make_tuple(Backend::cyclone_dds, 62)),
                         [](const auto& info) { return std::string(to_string(std::get<0>(info.param))); });
