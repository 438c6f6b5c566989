// Drop to newest, per subscription: what publish() leaves for the server thread to send.
#include "fanout.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "alloc_counter.hpp"

namespace palpate::view::detail {
namespace {

uint64_t frame_timestamp_ns(const std::vector<uint8_t>& frame) {
  uint64_t stamp_ns = 0;
  for (int i = 7; i >= 0; --i) stamp_ns = stamp_ns << 8 | frame[5 + i];
  return stamp_ns;
}

const uint8_t kPayload[] = {'{', '}'};

TEST(Fanout, KeepsOnlyTheNewestUnsentSampleAndCountsTheRest) {
  Fanout fanout(4);
  auto channel = fanout.add({"/a", "json", "A", "{}", "jsonschema"});
  Slot slot(9);
  EXPECT_FALSE(fanout.publish(channel->id, 1, kPayload, 2)) << "no subscriber yet";
  ASSERT_TRUE(Fanout::attach(*channel, &slot));
  EXPECT_TRUE(fanout.has_subscribers(channel->id));
  for (uint64_t stamp_ns : {10, 20, 30}) EXPECT_TRUE(fanout.publish(channel->id, stamp_ns, kPayload, 2));
  EXPECT_EQ(slot.dropped.load(), 2u);
  const std::vector<uint8_t>* frame = slot.take();
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame_timestamp_ns(*frame), 30u);
  EXPECT_EQ((*frame)[1], 9);  // the subscription's id, not the channel's
  EXPECT_EQ(slot.take(), nullptr) << "taken once";
  EXPECT_TRUE(fanout.publish(channel->id, 40, kPayload, 2));
  EXPECT_TRUE(fanout.publish(channel->id, 50, kPayload, 2));
  ASSERT_NE(frame = slot.take(), nullptr);
  EXPECT_EQ(frame_timestamp_ns(*frame), 50u);
  EXPECT_EQ(slot.dropped.load(), 3u);
  Fanout::detach(*channel, &slot);
  EXPECT_TRUE(Fanout::quiescent(*channel));
  EXPECT_FALSE(fanout.has_subscribers(channel->id));
  EXPECT_FALSE(fanout.publish(channel->id, 60, kPayload, 2));
}

TEST(Fanout, EverySubscriptionGetsItsOwnFrameUpToTheTableSize) {
  Fanout fanout(2);
  auto channel = fanout.add({"/a", "cdr", "A", "float64 x", "ros2msg"});
  Slot first(1), second(2), third(3);
  ASSERT_TRUE(Fanout::attach(*channel, &first));
  ASSERT_TRUE(Fanout::attach(*channel, &second));
  EXPECT_FALSE(Fanout::attach(*channel, &third)) << "table of 2";
  const uint8_t payload[] = {0, 1, 0, 0, 42};
  fanout.publish(channel->id, 5, payload, sizeof payload);
  const auto* a = first.take();
  const auto* b = second.take();
  ASSERT_TRUE(a && b);
  EXPECT_EQ((*a)[1], 1);
  EXPECT_EQ((*b)[1], 2);
  EXPECT_EQ(a->back(), 42);
  EXPECT_EQ(b->back(), 42);
}

TEST(Fanout, RemovedAndUnknownChannelsIgnorePublish) {
  Fanout fanout(4);
  auto channel = fanout.add({"/a", "json", "A", "{}", "jsonschema"});
  auto other = fanout.add({"/b", "json", "B", "{}", "jsonschema"});
  EXPECT_NE(channel->id, other->id);
  Slot slot(1);
  Fanout::attach(*channel, &slot);
  EXPECT_EQ(fanout.remove(channel->id), channel);
  EXPECT_EQ(fanout.remove(channel->id), nullptr);
  EXPECT_FALSE(fanout.publish(channel->id, 1, kPayload, 1));
  EXPECT_FALSE(fanout.publish(12345, 1, kPayload, 1));
  EXPECT_EQ(slot.take(), nullptr);
  EXPECT_EQ(fanout.channels().size(), 1u);
  EXPECT_GT(fanout.add({"/c", "json", "C", "{}", "jsonschema"})->id, other->id) << "ids are never reused";
}

TEST(Fanout, ConcurrentWriterAndReaderSeeIncreasingWholeFrames) {
  Fanout fanout(1);
  auto channel = fanout.add({"/a", "cdr", "A", "uint64 n", "ros2msg"});
  Slot slot(1);
  Fanout::attach(*channel, &slot);
  constexpr uint64_t kSamples = 200000;
  std::thread writer([&] {
    for (uint64_t n = 1; n <= kSamples; ++n) {
      uint8_t payload[64];
      for (uint8_t& byte : payload) byte = static_cast<uint8_t>(n);
      fanout.publish(channel->id, n, payload, sizeof payload);
    }
  });
  uint64_t last = 0, frames = 0;
  bool whole = true;
  while (last < kSamples) {
    const std::vector<uint8_t>* frame = slot.take();
    if (frame == nullptr) continue;
    const uint64_t n = frame_timestamp_ns(*frame);
    EXPECT_GT(n, last);
    for (size_t i = 13; i < frame->size(); ++i) whole &= (*frame)[i] == static_cast<uint8_t>(n);
    last = n;
    ++frames;
  }
  writer.join();
  EXPECT_TRUE(whole) << "a frame mixed two samples";
  EXPECT_EQ(frames + slot.dropped.load(), kSamples);
}

TEST(Fanout, ALatchedChannelKeepsItsNewestSampleWithoutSubscribers) {
  Fanout fanout(2);
  ChannelSpec spec{"/scene", "json", "S", "{}", "jsonschema"};
  spec.latched = true;
  auto channel = fanout.add(spec);
  ASSERT_NE(channel->latch, nullptr);
  EXPECT_EQ(channel->latch->latest(), nullptr) << "nothing published yet";
  EXPECT_FALSE(fanout.publish(channel->id, 10, kPayload, 2)) << "no subscriber to wake for";
  fanout.publish(channel->id, 20, kPayload, 2);
  for (int read = 0; read < 2; ++read) {  // reading does not consume it
    const std::vector<uint8_t>* frame = channel->latch->latest();
    ASSERT_NE(frame, nullptr);
    EXPECT_EQ(frame_timestamp_ns(*frame), 20u);
  }
  EXPECT_EQ(fanout.add({"/plain", "json", "P", "{}", "jsonschema"})->latch, nullptr);
}

TEST(Fanout, PublishDoesNotAllocateOnceSlotsFitTheSample) {
  Fanout fanout(4);
  auto channel = fanout.add({"/a", "cdr", "A", "uint8[] data", "ros2msg"});
  Slot slot(1);
  Fanout::attach(*channel, &slot);
  const std::vector<uint8_t> payload(4096, 7);
  for (uint64_t i = 0; i < 6; ++i) {  // every one of the three buffers grows once
    fanout.publish(channel->id, i, payload.data(), payload.size());
    slot.take();
  }
  palpate::test::CountAllocations allocations;
  for (uint64_t i = 0; i < 100; ++i) {
    fanout.publish(channel->id, i, payload.data(), payload.size());
    if (i % 3 == 0) slot.take();
  }
  EXPECT_EQ(allocations.count(), 0u);
}

}  // namespace
}  // namespace palpate::view::detail
