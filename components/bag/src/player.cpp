#include <palpate/bag/player.hpp>

#include <palpate/bag/bag_metadata.hpp>
#include <palpate/bag/mcap_reader.hpp>
#include <palpate/dds/generic.hpp>
#include <palpate/framework/log.hpp>
#include <palpate/msgs.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>

namespace palpate::bag {
namespace fs = std::filesystem;

namespace {

struct Output {
  const dds::TypeEntry* type;
  std::unique_ptr<dds::GenericPublisher> publisher;
  std::unique_ptr<dds::DynamicSample> sample;
};

/// How long the publishers outlive the last sample (see the end of play()).
constexpr std::chrono::milliseconds kLingerAfterLast{500};

dds::QosProfile offer_for(const ChannelInfo& channel) {
  dds::QosProfile q = dds::ros2_default();
  q.name = "palpate_bag_play";
  q.depth = 100;
  const auto it = channel.metadata.find("offered_qos_profiles");
  if (it == channel.metadata.end()) return q;
  const auto offers = parse_offered_qos_profiles(it->second);
  if (offers.empty()) return q;
  q.reliability = offers[0].reliability == OfferedQos::best_effort ? dds::Reliability::best_effort
                                                                  : dds::Reliability::reliable;
  q.durability = offers[0].durability == OfferedQos::transient_local ? dds::Durability::transient_local
                                                                    : dds::Durability::volatile_;
  return q;
}

/// Sleeps until `until`, waking every 50 ms to notice `stop`.
void sleep_until(std::chrono::steady_clock::time_point until, const std::atomic<bool>& stop) {
  while (!stop) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= until) return;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(until - now, std::chrono::milliseconds(50)));
  }
}

}  // namespace

std::pair<std::string, std::string> parse_remap(const std::string& rule) {
  const size_t sep = rule.find(":=");
  if (sep == std::string::npos || sep == 0 || sep + 2 >= rule.size())
    throw std::invalid_argument("remap '" + rule + "': expected /from:=/to");
  return {rule.substr(0, sep), rule.substr(sep + 2)};
}

std::vector<std::string> bag_files(const std::string& path) {
  const fs::path p(path);
  if (!fs::is_directory(p)) return {path};
  std::vector<std::string> out;
  if (fs::exists(p / "metadata.yaml")) {
    for (const BagFile& f : read_bag_metadata((p / "metadata.yaml").string()).files)
      out.push_back((p / f.path).string());
    return out;
  }
  for (const auto& e : fs::directory_iterator(p))
    if (e.path().extension() == ".mcap") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw McapError(McapError::Kind::io, 0, path + " has no metadata.yaml and no .mcap file");
  return out;
}

PlayResult play(dds::Participant& participant, const PlayerOptions& options, const std::atomic<bool>& stop) {
  const auto log = logger("bag_play");
  PlayResult result;
  const std::vector<std::string> files = bag_files(options.path);
  std::map<std::string, Output> outputs;  // by published topic; null publisher: skipped topic
  const double rate = options.rate > 0 ? options.rate : 1.0;

  // Publishers for every topic before the first message, so discovery runs before it.
  std::vector<std::map<uint16_t, Output*>> routes(files.size());
  for (size_t k = 0; k < files.size(); ++k) {
    McapReader reader(files[k]);
    const McapSummary summary = reader.summarize();
    for (const auto& [id, channel] : summary.channels) {
      const auto remap = options.remap.find(channel.topic);
      const std::string topic = remap == options.remap.end() ? channel.topic : remap->second;
      const bool wanted = options.topics.empty() ||
                          std::find(options.topics.begin(), options.topics.end(), channel.topic) != options.topics.end();
      auto [it, inserted] = outputs.try_emplace(topic);
      Output& out = it->second;
      if (inserted && wanted) {
        const auto schema = summary.schemas.find(channel.schema_id);
        out.type = schema == summary.schemas.end() ? nullptr : msgs::find_type(schema->second.name);
        if (!out.type) {
          log->warn("not playing {}: type {} is not one of palpate's IDL types", channel.topic,
                    schema == summary.schemas.end() ? "(no schema)" : schema->second.name);
        } else {
          out.publisher = std::make_unique<dds::GenericPublisher>(participant, topic, *out.type->support, offer_for(channel));
          out.sample = std::make_unique<dds::DynamicSample>(*out.type->support);
        }
      }
      routes[k][id] = out.publisher ? &out : nullptr;
    }
  }
  const auto wait_end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                                std::chrono::duration<double>(options.wait_for_subscribers_s));
  const auto all_matched = [&] {
    for (const auto& [topic, out] : outputs)
      if (out.publisher && out.publisher->matched() < 1) return false;
    return !options.ready || options.ready();
  };
  while (!stop && std::chrono::steady_clock::now() < wait_end && !all_matched())
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  // The delay comes after matching: the reader side may still be matching the writer.
  sleep_until(std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                       std::chrono::duration<double>(options.delay_s)),
              stop);

  do {
    bool started = false;
    uint64_t t0_ns = 0;
    std::chrono::steady_clock::time_point wall0;
    for (size_t k = 0; k < files.size() && !stop; ++k) {
      McapReader reader(files[k]);
      const ReadStatus st = reader.read(
          [&](const MessageView& m) {
            if (stop) return;
            const auto route = routes[k].find(m.channel_id);
            Output* out = route == routes[k].end() ? nullptr : route->second;
            if (!out) {
              ++result.skipped;
              return;
            }
            if (!started) {
              started = true;
              t0_ns = m.log_time_ns;
              wall0 = std::chrono::steady_clock::now();
            }
            const double offset_s = double(int64_t(m.log_time_ns - t0_ns)) * 1e-9 / rate;
            sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(std::max(offset_s, 0.0))),
                        stop);
            if (stop) return;
            if (!out->type->support->deserialize(m.data, m.length, out->sample->get())) {
              ++result.skipped;
              return;
            }
            if (out->publisher->publish(out->sample->get())) ++result.published;
          },
          true);
      if (st.error && result.passes == 0) {
        log->error("{}: stopped at byte {} ({} messages read before it): {}", files[k], st.stopped_at_offset,
                   st.messages, st.error->what());
        result.errors.push_back(*st.error);
        result.damaged_files.push_back(files[k]);
      }
    }
    if (!stop) ++result.passes;
    if (options.loop && !started) {  // nothing playable: looping would only spin
      log->warn("--loop: a pass published nothing, stopping");
      break;
    }
  } while (options.loop && !stop);
  // The publishers go when this returns: give the last samples time to reach (and, when
  // reliable, be acknowledged by) their readers first — the last sample of a play was lost
  // when its writer was deleted right after writing it.
  sleep_until(std::chrono::steady_clock::now() + kLingerAfterLast, stop);
  return result;
}

}  // namespace palpate::bag
