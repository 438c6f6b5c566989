// The publisher side of FoxgloveServer: channels and one "newest sample" slot per
// subscription. publish() writes slots from DDS threads; the server thread takes them.
// A slot's contents are guarded by its channel's mutex, held only to copy or swap bytes.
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

struct Slot {
  explicit Slot(uint32_t id) : subscription_id(id) {}
  const uint32_t subscription_id;
  // Guarded by the channel's mutex.
  std::vector<uint8_t> frame;  // the newest encoded Message Data frame, if has_pending
  bool has_pending = false;
  // Written under the channel's mutex (dropped) or on the server thread (sent); read anywhere.
  std::atomic<uint64_t> dropped{0};
  std::atomic<uint64_t> sent{0};
};

struct Channel {
  Channel(uint32_t channel_id, ChannelSpec channel_spec) : id(channel_id), spec(std::move(channel_spec)) {}
  const uint32_t id;
  const ChannelSpec spec;
  std::mutex mutex;
  std::vector<std::shared_ptr<Slot>> slots;  // guarded by mutex
  std::atomic<size_t> subscriber_count{0};
};

class Fanout {
 public:
  std::shared_ptr<Channel> add(const ChannelSpec& spec);
  std::shared_ptr<Channel> remove(uint32_t channel_id);  // null if unknown
  std::vector<std::pair<uint32_t, ChannelSpec>> channels() const;
  bool has_subscribers(uint32_t channel_id) const;

  // Writes the frame into every slot of the channel, overwriting (and counting as dropped)
  // an unsent one. Returns whether any slot was written.
  bool publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, size_t size);

  static void attach(Channel& channel, const std::shared_ptr<Slot>& slot);
  static void detach(Channel& channel, const std::shared_ptr<Slot>& slot);
  // Swaps the pending frame into `out` (whose old buffer the slot keeps for reuse).
  static bool take(Channel& channel, Slot& slot, std::vector<uint8_t>& out);

 private:
  mutable std::shared_mutex mutex_;  // guards channels_ (the map, not the channels)
  std::map<uint32_t, std::shared_ptr<Channel>> channels_;
  uint32_t next_id_ = 1;
};

}  // namespace palpate::view::detail
