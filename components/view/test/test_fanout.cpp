// Drop to newest, per subscription: what publish() leaves for the server thread to send.
#include "fanout.hpp"

#include <gtest/gtest.h>

#include "alloc_counter.hpp"

namespace palpate::view::detail {
namespace {

uint64_t frame_timestamp_ns(const std::vector<uint8_t>& frame) {
  uint64_t stamp_ns = 0;
  for (int i = 7; i >= 0; --i) stamp_ns = stamp_ns << 8 | frame[5 + i];
  return stamp_ns;
}

TEST(Fanout, KeepsOnlyTheNewestUnsentSampleAndCountsTheRest) {
  Fanout fanout;
  auto channel = fanout.add({"/a", "json", "A", "{}", "jsonschema"});
  auto slot = std::make_shared<Slot>(9);
  const uint8_t payload[] = {'{', '}'};
  EXPECT_FALSE(fanout.publish(channel->id, 1, payload, 2)) << "no subscriber yet";
  Fanout::attach(*channel, slot);
  EXPECT_TRUE(fanout.has_subscribers(channel->id));
  for (uint64_t stamp_ns : {10, 20, 30}) EXPECT_TRUE(fanout.publish(channel->id, stamp_ns, payload, 2));
  EXPECT_EQ(slot->dropped.load(), 2u);
  std::vector<uint8_t> frame;
  ASSERT_TRUE(Fanout::take(*channel, *slot, frame));
  EXPECT_EQ(frame_timestamp_ns(frame), 30u);
  EXPECT_EQ(frame[1], 9);  // the subscription's id, not the channel's
  EXPECT_FALSE(Fanout::take(*channel, *slot, frame)) << "taken once";
  Fanout::detach(*channel, slot);
  EXPECT_FALSE(fanout.has_subscribers(channel->id));
  EXPECT_FALSE(fanout.publish(channel->id, 40, payload, 2));
}

TEST(Fanout, EverySubscriptionGetsItsOwnFrame) {
  Fanout fanout;
  auto channel = fanout.add({"/a", "cdr", "A", "float64 x", "ros2msg"});
  auto first = std::make_shared<Slot>(1), second = std::make_shared<Slot>(2);
  Fanout::attach(*channel, first);
  Fanout::attach(*channel, second);
  const uint8_t payload[] = {0, 1, 0, 0, 42};
  fanout.publish(channel->id, 5, payload, sizeof payload);
  std::vector<uint8_t> a, b;
  ASSERT_TRUE(Fanout::take(*channel, *first, a));
  ASSERT_TRUE(Fanout::take(*channel, *second, b));
  EXPECT_EQ(a[1], 1);
  EXPECT_EQ(b[1], 2);
  EXPECT_EQ(a.back(), 42);
  EXPECT_EQ(b.back(), 42);
}

TEST(Fanout, RemovedAndUnknownChannelsIgnorePublish) {
  Fanout fanout;
  auto channel = fanout.add({"/a", "json", "A", "{}", "jsonschema"});
  auto other = fanout.add({"/b", "json", "B", "{}", "jsonschema"});
  EXPECT_NE(channel->id, other->id);
  Fanout::attach(*channel, std::make_shared<Slot>(1));
  EXPECT_EQ(fanout.remove(channel->id), channel);
  EXPECT_EQ(fanout.remove(channel->id), nullptr);
  const uint8_t payload[] = {1};
  EXPECT_FALSE(fanout.publish(channel->id, 1, payload, 1));
  EXPECT_FALSE(fanout.publish(12345, 1, payload, 1));
  EXPECT_EQ(fanout.channels().size(), 1u);
  EXPECT_GT(fanout.add({"/c", "json", "C", "{}", "jsonschema"})->id, other->id) << "ids are never reused";
}

TEST(Fanout, PublishDoesNotAllocateOnceSlotsFitTheSample) {
  Fanout fanout;
  auto channel = fanout.add({"/a", "cdr", "A", "uint8[] data", "ros2msg"});
  auto slot = std::make_shared<Slot>(1);
  Fanout::attach(*channel, slot);
  const std::vector<uint8_t> payload(4096, 7);
  std::vector<uint8_t> frame;
  fanout.publish(channel->id, 1, payload.data(), payload.size());
  Fanout::take(*channel, *slot, frame);  // the server keeps one buffer, the slot the other
  fanout.publish(channel->id, 2, payload.data(), payload.size());
  Fanout::take(*channel, *slot, frame);
  palpate::test::CountAllocations allocations;
  for (uint64_t i = 0; i < 100; ++i) {
    fanout.publish(channel->id, i, payload.data(), payload.size());
    if (i % 3 == 0) Fanout::take(*channel, *slot, frame);
  }
  EXPECT_EQ(allocations.count(), 0u);
}

}  // namespace
}  // namespace palpate::view::detail
