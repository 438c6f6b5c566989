#include "fanout.hpp"

#include <algorithm>

namespace palpate::view::detail {

std::shared_ptr<Channel> Fanout::add(const ChannelSpec& spec) {
  std::unique_lock lock(mutex_);
  const uint32_t id = next_id_++;
  auto channel = std::make_shared<Channel>(id, spec);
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
  // Checked without the lock: most channels have no subscriber most of the time.
  if (channel.subscriber_count.load(std::memory_order_relaxed) == 0) return false;
  std::lock_guard lock(channel.mutex);
  for (const auto& slot : channel.slots) {
    if (slot->has_pending) slot->dropped.fetch_add(1, std::memory_order_relaxed);
    protocol::encode_message_data(slot->subscription_id, timestamp_ns, data, size, slot->frame);
    slot->has_pending = true;
  }
  return !channel.slots.empty();
}

void Fanout::attach(Channel& channel, const std::shared_ptr<Slot>& slot) {
  std::lock_guard lock(channel.mutex);
  channel.slots.push_back(slot);
  channel.subscriber_count.store(channel.slots.size(), std::memory_order_relaxed);
}

void Fanout::detach(Channel& channel, const std::shared_ptr<Slot>& slot) {
  std::lock_guard lock(channel.mutex);
  channel.slots.erase(std::remove(channel.slots.begin(), channel.slots.end(), slot), channel.slots.end());
  channel.subscriber_count.store(channel.slots.size(), std::memory_order_relaxed);
}

bool Fanout::take(Channel& channel, Slot& slot, std::vector<uint8_t>& out) {
  std::lock_guard lock(channel.mutex);
  if (!slot.has_pending) return false;
  out.swap(slot.frame);
  slot.has_pending = false;
  return true;
}

}  // namespace palpate::view::detail
