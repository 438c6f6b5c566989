// The publisher side of FoxgloveServer: channels, and per subscription a latest-value
// mailbox that publish() writes from DDS threads and the server thread reads.
//
// Why lock-free between the two sides: the server thread is niced, so on a busy machine it
// can be off the CPU for tens of milliseconds; a lock it held at that moment would stall the
// publisher just as long (priority inversion). Here the server thread never takes a lock a
// publisher waits for: publishers of one channel serialise among themselves only
// (Channel::publish_mutex), each Slot is a triple buffer, and the channel's slot table is
// an array of atomic pointers that only the server thread changes.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <vector>

#include "palpate/view/foxglove_protocol.hpp"

namespace palpate::view::detail {

// Triple buffer: the writer fills `back`, then swaps it with `middle` marking it fresh; the
// reader swaps a fresh `middle` with `front`. Neither waits; an unread fresh frame that the
// writer replaces is counted as dropped (drop to newest).
class Slot {
 public:
  explicit Slot(uint32_t subscription_id) : subscription_id_(subscription_id) {}
  uint32_t subscription_id() const { return subscription_id_; }

  // Publisher side: one writer at a time (the channel's publish_mutex).
  void write(uint64_t timestamp_ns, const uint8_t* data, size_t size);
  // Server thread: the newest unread frame, or null. Valid until the next take().
  const std::vector<uint8_t>* take();
  // Server thread: the newest frame ever written, read or not, or null. For latches.
  const std::vector<uint8_t>* latest();

  std::atomic<uint64_t> dropped{0};
  std::atomic<uint64_t> sent{0};

 private:
  static constexpr int kFresh = 4;
  const uint32_t subscription_id_;
  std::vector<uint8_t> buffers_[3];
  int back_ = 0;                 // the writer's
  int front_ = 1;                // the reader's
  std::atomic<int> middle_{2};   // buffer index | kFresh
};

struct Channel {
  Channel(uint32_t channel_id, ChannelSpec channel_spec, size_t max_slots);
  const uint32_t id;
  const ChannelSpec spec;
  std::mutex publish_mutex;  // publishers only; never taken by the server thread
  // Written by the server thread only; a null entry is free.
  std::unique_ptr<std::atomic<Slot*>[]> slots;
  const size_t max_slots;
  std::atomic<size_t> subscriber_count{0};
  std::atomic<int> active_publishers{0};  // publishers that may hold a slot pointer
  // The newest sample of a latched channel (spec.latched), written under publish_mutex.
  std::unique_ptr<Slot> latch;
};

class Fanout {
 public:
  // max_slots_per_channel: a client holds at most one subscription per channel, so the
  // server's client limit bounds it.
  explicit Fanout(size_t max_slots_per_channel) : max_slots_(max_slots_per_channel) {}

  std::shared_ptr<Channel> add(const ChannelSpec& spec);
  std::shared_ptr<Channel> remove(uint32_t channel_id);  // null if unknown
  std::vector<std::pair<uint32_t, ChannelSpec>> channels() const;
  bool has_subscribers(uint32_t channel_id) const;

  // Any thread. Writes the frame into every slot of the channel; returns whether any was
  // written (so whether the server thread has something to send).
  bool publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, size_t size);

  // Server thread only. attach fails (false) when the channel's table is full. After
  // detach a publisher may still be writing the slot: keep it alive until quiescent().
  static bool attach(Channel& channel, Slot* slot);
  static void detach(Channel& channel, const Slot* slot);
  // True once no publisher that could have seen a detached slot is still inside publish().
  static bool quiescent(const Channel& channel);

 private:
  const size_t max_slots_;
  mutable std::shared_mutex mutex_;  // guards channels_ (the map, not the channels)
  std::map<uint32_t, std::shared_ptr<Channel>> channels_;
  uint32_t next_id_ = 1;
};

}  // namespace palpate::view::detail
