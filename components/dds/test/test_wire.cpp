// The bytes on the wire are what ROS 2 expects.
#include <palpate/dds/participant.hpp>
#include <palpate/msgs.hpp>

#include <gtest/gtest.h>

#include <vector>

using namespace palpate::dds;

namespace {
template <class T>
std::vector<uint8_t> wire(const T& sample) {
  const TypeSupport& ts = type_support<T>();
  std::vector<uint8_t> buf(ts.serialized_size(&sample));
  size_t len = 0;
  EXPECT_TRUE(ts.serialize(&sample, buf.data(), buf.size(), &len));
  buf.resize(len);
  return buf;
}
}  // namespace

TEST(Wire, StringHelloWorldIsRos2Bytes) {
  std_msgs::msg::dds_::String_ s;
  s.data("hello world");
  const std::vector<uint8_t> expected = {0x00, 0x01, 0x00, 0x00, 0x0c, 0x00, 0x00, 0x00, 0x68, 0x65,
                                         0x6c, 0x6c, 0x6f, 0x20, 0x77, 0x6f, 0x72, 0x6c, 0x64, 0x00};
  EXPECT_EQ(wire(s), expected);
}

TEST(Wire, JointStateLayoutByHand) {
  sensor_msgs::msg::dds_::JointState_ js;
  js.header().stamp().sec(1);
  js.header().stamp().nanosec(2);
  js.header().frame_id("a");
  js.name({"q"});
  js.position({1.0});
  const std::vector<uint8_t> b = wire(js);
  // header 4 | sec 4 | nanosec 4 | frame_id len 4 "a\0" pad 2 | name: n=1, len 2, "q\0", pad 2
  // | position: n=1 (body offset 28), 1.0 at 32 (8-aligned in the body) | velocity n=0 | effort n=0
  const std::vector<uint8_t> expected = {
      0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, 'a', 0, 0, 0,
      1, 0, 0, 0, 2, 0, 0, 0, 'q', 0, 0, 0, 1, 0, 0, 0,
      0, 0, 0, 0, 0, 0, 0xf0, 0x3f, 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(b, expected);
}

TEST(Wire, TypeNamesFollowRos2Convention) {
  EXPECT_STREQ(type_support<sensor_msgs::msg::dds_::JointState_>().dds_name, "sensor_msgs::msg::dds_::JointState_");
  EXPECT_STREQ(type_support<sensor_msgs::msg::dds_::JointState_>().ros_name, "sensor_msgs/msg/JointState");
  EXPECT_STREQ(type_support<palpate_msgs::msg::dds_::ContactState_>().dds_name, "palpate_msgs::msg::dds_::ContactState_");
  for (const auto& t : palpate::msgs::all_types()) {
    const std::string n = t.support->dds_name;
    EXPECT_NE(n.find("::msg::dds_::"), std::string::npos) << n;
    EXPECT_EQ(n.back(), '_') << n;
  }
  EXPECT_GE(palpate::msgs::all_types().size(), 29u);
}

TEST(Wire, AStringHoldingANulIsRejected) {
  // fuzz/regressions/cdr/key_value_nul (found by fuzz_cdr): Fast CDR decodes a string with a NUL
  // inside and serializes it only up to the NUL, so the sample changed when sent on.
  using KeyValue = diagnostic_msgs::msg::dds_::KeyValue_;
  const uint8_t nul_inside[] = {0x00, 0x01, 0x00, 0x00, 2, 0, 0, 0, 'a', 0, 0, 0, 4, 0, 0, 0, 'b', 0, 'c', 0};
  const uint8_t plain[] = {0x00, 0x01, 0x00, 0x00, 2, 0, 0, 0, 'a', 0, 0, 0, 4, 0, 0, 0, 'b', 'x', 'c', 0};
  KeyValue kv;
  EXPECT_FALSE(type_support<KeyValue>().deserialize(nul_inside, sizeof nul_inside, &kv));
  ASSERT_TRUE(type_support<KeyValue>().deserialize(plain, sizeof plain, &kv));
  EXPECT_EQ(kv.value(), "bxc");
}

TEST(Wire, MalformedBuffersAreRejected) {
  const TypeSupport& ts = type_support<sensor_msgs::msg::dds_::JointState_>();
  DynamicSample s(ts);
  const uint8_t too_short[] = {0, 1};
  EXPECT_FALSE(ts.deserialize(too_short, sizeof too_short, s.get()));
  const uint8_t xcdr2[] = {0, 7, 0, 0, 1, 0, 0, 0};
  EXPECT_FALSE(ts.deserialize(xcdr2, sizeof xcdr2, s.get()));
  // A sequence claiming 2^32-1 names in a 24-byte buffer must not allocate or read past it.
  const uint8_t huge[] = {0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0};
  EXPECT_FALSE(ts.deserialize(huge, sizeof huge, s.get()));
  // Every truncation of a valid sample is rejected, none crashes.
  sensor_msgs::msg::dds_::JointState_ js;
  palpate::msgs::fill_sample(js, 3);
  std::vector<uint8_t> good(ts.serialized_size(&js));
  size_t len = 0;
  ASSERT_TRUE(ts.serialize(&js, good.data(), good.size(), &len));
  for (size_t cut = 0; cut < len; ++cut) EXPECT_FALSE(ts.deserialize(good.data(), cut, s.get())) << cut;
  EXPECT_TRUE(ts.deserialize(good.data(), len, s.get()));
  EXPECT_TRUE(ts.equal(s.get(), &js));
}
