// One side of the type round-trip test: `pub` publishes a sample of every IDL type (filled
// from a seed with extreme values, non-empty strings and sequences) on its own topic;
// `sub` checks that each arrives equal to an independently filled copy, byte for byte.
//
// usage: interop_peer pub|sub BACKEND DOMAIN PREFIX SEED TIMEOUT_S
// exit: 0 all types verified (sub) / ran to timeout or SIGTERM (pub); 1 mismatch or timeout.
#include <palpate/dds/generic.hpp>
#include <palpate/msgs.hpp>

#include <chrono>
#include <csignal>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <thread>
#include <vector>

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

std::string topic_for(const std::string& prefix, const palpate::dds::TypeSupport& ts) {
  std::string n = ts.ros_name;  // pkg/msg/Name
  for (auto& c : n) if (c == '/') c = '_';
  return prefix + "/" + n;
}
// Equal, except that a payload may be padded to a multiple of 4 with zeros, the count of
// which a writer may state in the encapsulation options (byte 3), as Cyclone does.
bool same_wire_bytes(const uint8_t* mine, size_t mine_len, const uint8_t* got, size_t got_len) {
  if (got_len < mine_len || got_len > mine_len + 3 || mine_len < 4) return false;
  if (std::memcmp(mine, got, 3) != 0) return false;
  if (got[3] != mine[3] && got[3] != got_len - mine_len) return false;
  if (std::memcmp(mine + 4, got + 4, mine_len - 4) != 0) return false;
  for (size_t i = mine_len; i < got_len; ++i)
    if (got[i] != 0) return false;
  return true;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace palpate;
  if (argc != 7) {
    std::cerr << "usage: interop_peer pub|sub BACKEND DOMAIN PREFIX SEED TIMEOUT_S\n";
    return 2;
  }
  const std::string role = argv[1];
  dds::ParticipantOptions opts;
  opts.backend = dds::parse_backend(argv[2]);
  opts.domain_id = std::atoi(argv[3]);
  opts.name = "interop_" + role;
  const std::string prefix = argv[4];
  const uint32_t seed = static_cast<uint32_t>(std::atoi(argv[5]));
  const double timeout_s = std::atof(argv[6]);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);

  dds::QosProfile qos = dds::ros2_default();
  qos.durability = dds::Durability::transient_local;
  qos.depth = 1;
  auto participant = dds::Participant::create(opts);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  const auto& types = msgs::all_types();

  if (role == "pub") {
    std::vector<std::unique_ptr<dds::DynamicSample>> samples;
    std::vector<std::unique_ptr<dds::GenericPublisher>> pubs;
    for (const auto& t : types) {
      samples.push_back(std::make_unique<dds::DynamicSample>(*t.support));
      t.fill_sample(samples.back()->get(), seed);
      pubs.push_back(std::make_unique<dds::GenericPublisher>(*participant, topic_for(prefix, *t.support),
                                                             *t.support, qos));
    }
    while (!g_stop && std::chrono::steady_clock::now() < deadline) {
      for (size_t i = 0; i < pubs.size(); ++i) {
        if (!pubs[i]->publish(samples[i]->get())) {
          std::cerr << "publish failed for " << types[i].support->dds_name << "\n";
          return 1;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return 0;
  }

  std::mutex mutex;
  std::set<std::string> verified;
  std::map<std::string, std::string> failures;
  std::vector<std::unique_ptr<dds::DynamicSample>> expected;
  std::vector<std::unique_ptr<dds::GenericSubscription>> subs;
  for (const auto& t : types) {
    expected.push_back(std::make_unique<dds::DynamicSample>(*t.support));
    t.fill_sample(expected.back()->get(), seed);
    const dds::TypeSupport* ts = t.support;
    const void* want = expected.back()->get();
    subs.push_back(std::make_unique<dds::GenericSubscription>(
        *participant, topic_for(prefix, *ts), *ts, qos,
        [&, ts, want](const void* got, const uint8_t* bytes, size_t length, const dds::SampleInfo&) {
          std::vector<uint8_t> mine(ts->serialized_size(want));
          size_t mine_len = 0;
          const bool ser_ok = ts->serialize(want, mine.data(), mine.size(), &mine_len);
          std::lock_guard<std::mutex> lock(mutex);
          if (!ts->equal(got, want)) {
            failures[ts->dds_name] = "decoded sample differs";
          } else if (!ser_ok || !same_wire_bytes(mine.data(), mine_len, bytes, length)) {
            failures[ts->dds_name] = "wire bytes differ from the local serializer's";
          } else {
            verified.insert(ts->dds_name);
          }
        }));
  }
  while (!g_stop && std::chrono::steady_clock::now() < deadline) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failures.empty() || verified.size() == types.size()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::lock_guard<std::mutex> lock(mutex);
  for (const auto& [name, why] : failures) std::cout << "FAIL " << name << ": " << why << "\n";
  for (const auto& t : types)
    if (!verified.count(t.support->dds_name) && !failures.count(t.support->dds_name))
      std::cout << "MISSING " << t.support->dds_name << "\n";
  std::cout << "verified " << verified.size() << "/" << types.size() << " types\n";
  return (failures.empty() && verified.size() == types.size()) ? 0 : 1;
}
