#include "topic_bridge.hpp"

#include <palpate/framework/log.hpp>
#include <palpate/msgs.hpp>

namespace palpate::view {

namespace {
/// Polls a topic may go without writers before its channel goes: discovery of a restarting
/// writer can lag by a poll, and a channel that flickers confuses clients.
constexpr int kMissingPollsBeforeRemoval = 3;

/// A reader every writer of the topic matches: best-effort and volatile match anything; a
/// topic whose writers all keep history (transient local, reliable: the scene) is read that
/// way so a new subscriber gets the newest sample at once.
dds::QosProfile reader_qos_for(const std::vector<const dds::EndpointInfo*>& writers) {
  dds::QosProfile q;
  q.name = "view";
  q.history = dds::History::keep_last;
  q.depth = 1;
  bool all_reliable = true, all_transient = true;
  for (const auto* w : writers) {
    all_reliable &= w->qos.reliability == dds::Reliability::reliable;
    all_transient &= w->qos.durability == dds::Durability::transient_local;
  }
  q.reliability = all_reliable ? dds::Reliability::reliable : dds::Reliability::best_effort;
  q.durability = all_transient && all_reliable ? dds::Durability::transient_local : dds::Durability::volatile_;
  return q;
}
}  // namespace

TopicBridge::TopicBridge(dds::Participant& participant, FoxgloveServer& server)
    : participant_(participant), server_(server) {}

TopicBridge::~TopicBridge() {
  for (auto& [key, c] : channels_) {
    c.reader.reset();
    server_.remove_channel(c.id);
  }
}

void TopicBridge::open_reader(Channel& c) {
  const dds::TypeEntry* type = msgs::find_type(c.dds_type);
  if (!type) return;
  const uint32_t id = c.id;
  FoxgloveServer* server = &server_;
  try {
    c.reader = std::make_unique<dds::GenericSubscription>(
        participant_, c.topic, *type->support, c.reader_qos,
        [server, id](const void*, const uint8_t* bytes, size_t length, const dds::SampleInfo&) {
          server->publish(id, static_cast<uint64_t>(dds::now_ns()), bytes, length);
        });
  } catch (const std::exception& e) {
    palpate::logger("view")->warn("cannot read {}: {}", c.topic, e.what());
  }
}

void TopicBridge::refresh(bool discover) {
  if (discover) discover_channels();
  for (auto& [key, c] : channels_) {
    const bool wanted = server_.has_subscribers(c.id);
    if (wanted && !c.reader) open_reader(c);
    if (!wanted && c.reader) c.reader.reset();
  }
}

void TopicBridge::discover_channels() {
  // Writers by topic and type; endpoints of this participant count (the view's own topics).
  std::map<std::string, std::vector<const dds::EndpointInfo*>> writers;
  const std::vector<dds::EndpointInfo> endpoints = participant_.endpoints();
  for (const auto& e : endpoints) {
    if (e.kind != dds::EndpointInfo::Kind::writer || e.dds_topic.rfind("rt/", 0) != 0) continue;
    writers[e.topic + '\n' + e.type_name].push_back(&e);
  }
  for (auto& [key, list] : writers) {
    if (channels_.count(key)) {
      channels_[key].missing_polls = 0;
      continue;
    }
    const std::string& topic = list.front()->topic;
    const std::string& dds_type = list.front()->type_name;
    const dds::TypeEntry* type = msgs::find_type(dds_type);
    const char* schema = type ? msgs::ros2msg_schema(dds_type) : nullptr;
    if (!type || !schema) {
      if (unknown_.insert(topic + " (" + dds_type + ")").second)
        palpate::logger("view")->info("not bridged: {} has type {}, unknown to palpate", topic, dds_type);
      continue;
    }
    Channel c;
    c.topic = topic;
    c.dds_type = dds_type;
    c.reader_qos = reader_qos_for(list);
    // Transient-local topics (the scene, scene markers) are latched: a client subscribing
    // after the reader already exists still gets the newest sample at once.
    const bool latched = c.reader_qos.durability == dds::Durability::transient_local;
    c.id = server_.add_channel({topic, "cdr", type->support->ros_name, schema, "ros2msg", latched});
    channels_.emplace(key, std::move(c));
  }
  for (auto it = channels_.begin(); it != channels_.end();) {
    if (!writers.count(it->first) && ++it->second.missing_polls >= kMissingPollsBeforeRemoval) {
      it->second.reader.reset();
      server_.remove_channel(it->second.id);
      it = channels_.erase(it);
    } else {
      ++it;
    }
  }
}

}  // namespace palpate::view
