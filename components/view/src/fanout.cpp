#include "fanout.hpp"

namespace palpate::view::detail {

void Slot::write(uint64_t timestamp_ns, const uint8_t* data, size_t size) {
  protocol::encode_message_data(subscription_id_, timestamp_ns, data, size, buffers_[back_]);
  const int previous = middle_.exchange(back_ | kFresh);
  if ((previous & kFresh) != 0) dropped.fetch_add(1, std::memory_order_relaxed);
  back_ = previous & ~kFresh;
}

const std::vector<uint8_t>* Slot::take() {
  if ((middle_.load() & kFresh) == 0) return nullptr;
  // Only the writer sets kFresh, so the middle buffer is still fresh (or fresher) here.
  front_ = middle_.exchange(front_) & ~kFresh;
  return &buffers_[front_];
}

const std::vector<uint8_t>* Slot::latest() {
  take();
  // Frames are never empty (13 header bytes), so an empty front buffer means none yet.
  return buffers_[front_].empty() ? nullptr : &buffers_[front_];
}

Channel::Channel(uint32_t channel_id, ChannelSpec channel_spec, size_t max_slot_count)
    : id(channel_id),
      spec(std::move(channel_spec)),
      slots(new std::atomic<Slot*>[max_slot_count]),
      max_slots(max_slot_count) {
  for (size_t i = 0; i < max_slots; ++i) slots[i].store(nullptr, std::memory_order_relaxed);
  if (spec.latched) latch = std::make_unique<Slot>(0);
}

std::shared_ptr<Channel> Fanout::add(const ChannelSpec& spec) {
  std::unique_lock lock(mutex_);
  const uint32_t id = next_id_++;
  auto channel = std::make_shared<Channel>(id, spec, max_slots_);
  channels_.emplace(id, channel);
  return channel;
}

std::shared_ptr<Channel> Fanout::remove(uint32_t channel_id) {
  std::unique_lock lock(mutex_);
  auto it = channels_.find(channel_id);
  if (it == channels_.end()) return nullptr;
  auto channel = std::move(it->second);
  channels_.erase(it);
  return channel;
}

std::vector<std::pair<uint32_t, ChannelSpec>> Fanout::channels() const {
  std::shared_lock lock(mutex_);
  std::vector<std::pair<uint32_t, ChannelSpec>> list;
  for (const auto& [id, channel] : channels_) list.emplace_back(id, channel->spec);
  return list;
}

bool Fanout::has_subscribers(uint32_t channel_id) const {
  std::shared_lock lock(mutex_);
  auto it = channels_.find(channel_id);
  return it != channels_.end() && it->second->subscriber_count.load(std::memory_order_relaxed) > 0;
}

bool Fanout::publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, size_t size) {
  std::shared_lock map_lock(mutex_);
  auto it = channels_.find(channel_id);
  if (it == channels_.end()) return false;
  Channel& channel = *it->second;
  // Most channels have no subscriber most of the time.
  if (channel.subscriber_count.load(std::memory_order_relaxed) == 0 && !channel.latch) return false;
  // Announced before any slot pointer is read, withdrawn after the last use (see quiescent).
  channel.active_publishers.fetch_add(1, std::memory_order_seq_cst);
  bool written = false;
  {
    std::lock_guard lock(channel.publish_mutex);
    if (channel.latch) channel.latch->write(timestamp_ns, data, size);
    for (size_t i = 0; i < channel.max_slots; ++i) {
      Slot* slot = channel.slots[i].load(std::memory_order_seq_cst);
      if (slot == nullptr) continue;
      slot->write(timestamp_ns, data, size);
      written = true;
    }
  }
  channel.active_publishers.fetch_sub(1, std::memory_order_seq_cst);
  return written;
}

bool Fanout::attach(Channel& channel, Slot* slot) {
  for (size_t i = 0; i < channel.max_slots; ++i) {
    if (channel.slots[i].load(std::memory_order_relaxed) != nullptr) continue;
    channel.slots[i].store(slot, std::memory_order_seq_cst);
    channel.subscriber_count.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  return false;
}

void Fanout::detach(Channel& channel, const Slot* slot) {
  for (size_t i = 0; i < channel.max_slots; ++i) {
    if (channel.slots[i].load(std::memory_order_relaxed) != slot) continue;
    channel.slots[i].store(nullptr, std::memory_order_seq_cst);
    channel.subscriber_count.fetch_sub(1, std::memory_order_relaxed);
    return;
  }
}

bool Fanout::quiescent(const Channel& channel) {
  // A publisher that read the slot announced itself before (seq_cst) and withdraws after;
  // one that announces later reads the null entry. So seeing zero once after detach is enough.
  return channel.active_publishers.load(std::memory_order_seq_cst) == 0;
}

}  // namespace palpate::view::detail
