// A FoxgloveServer with test channels, for tests/checkers/foxglove_ws_check.mjs.
//
//   palpate_view_server_fixture [--port N] [--root DIR] [--rate_hz R]
//
// Prints "port N" on stdout, then publishes at R (1000) Hz until "quit" or until killed:
//   /counter/cdr   cdr, ros2msg "float64 x\nfloat64 y": x = n, y = n / 2 (hand-written CDR)
//   /counter/json  json, jsonschema: {"n": n}
//   /bulk          json, 16 KiB of '{"n":n,"pad":"xxx…"}' at R / 5: fills a stalled client
//   /latched       json, latched, published once at start: {"once":true} at kEpochNs
// with timestamp_ns = kEpochNs + n · 1 ms for sample n (above 2^53: tests the full u64).
// stdin commands, one a line, each answered by one stdout line:
//   add     → "added ID"    adds /dynamic (json)       remove → "removed ID"
//   stats   → one JSON line: server stats, publish cost, subscriber callbacks seen
//   quit    → stops the publisher, destroys the server (closing its clients), exits 0
// At the end of stdin it keeps serving until killed, so it also runs by hand.
// HTTP mounts: "/" → --root, "/three" → /usr/share/javascript/three (Debian's libjs-three).
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "palpate/view/foxglove_server.hpp"

namespace {

using namespace palpate::view;
using Clock = std::chrono::steady_clock;

constexpr uint64_t kEpochNs = 1'700'000'000'000'000'000ull;
constexpr size_t kBulkBytes = 16 * 1024;

std::vector<uint8_t> point_cdr(double x, double y) {
  // Little-endian CDR encapsulation header, then two 8-byte doubles, already aligned.
  std::vector<uint8_t> bytes(4 + 2 * sizeof(double), 0);
  bytes[1] = 0x01;
  std::memcpy(&bytes[4], &x, sizeof x);
  std::memcpy(&bytes[4 + sizeof x], &y, sizeof y);
  return bytes;
}

struct PublishCost {
  std::mutex mutex;
  uint64_t calls = 0;
  uint64_t rounds = 0;  // one per period: two or three publish() calls
  uint64_t total_ns = 0;
  uint64_t max_ns = 0;
  // Publish groups during which the thread slept (a voluntary context switch): a blocked
  // publish(), as opposed to one merely preempted on a busy machine.
  uint64_t slept = 0;
};

long voluntary_switches() {
  rusage usage{};
  ::getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_nvcsw;
}

}  // namespace

int main(int argc, char** argv) {
  ServerOptions options;
  options.port = 0;
  options.name = "palpate-view-fixture";
  options.metadata = {{"fixture", "palpate_view_server_fixture"}};
  std::string root = ".";
  double rate_hz = 1000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--port") options.port = std::stoi(argv[i + 1]);
    else if (flag == "--root") root = argv[i + 1];
    else if (flag == "--rate_hz") rate_hz = std::stod(argv[i + 1]);
    else {
      std::cerr << "unknown flag " << flag << "\n";
      return 2;
    }
  }
  options.http_mounts = {{"/", root}, {"/three", "/usr/share/javascript/three"}};

  std::mutex events_mutex;
  nlohmann::json first_events = nlohmann::json::array(), last_events = nlohmann::json::array();
  Callbacks callbacks;
  callbacks.on_first_subscriber = [&](uint32_t id) {
    std::lock_guard lock(events_mutex);
    first_events.push_back(id);
  };
  callbacks.on_last_unsubscriber = [&](uint32_t id) {
    std::lock_guard lock(events_mutex);
    last_events.push_back(id);
  };
  callbacks.on_log = [](LogLevel, const std::string& text) { std::cerr << "[view] " << text << "\n"; };

  FoxgloveServer server(options, callbacks);
  const uint32_t cdr_id = server.add_channel(
      {"/counter/cdr", "cdr", "palpate_test/msg/Point2", "float64 x\nfloat64 y\n", "ros2msg"});
  const uint32_t json_id = server.add_channel(
      {"/counter/json", "json", "palpate_test/Counter",
       R"({"type":"object","properties":{"n":{"type":"integer"}}})", "jsonschema"});
  const uint32_t bulk_id = server.add_channel(
      {"/bulk", "json", "palpate_test/Bulk", R"({"type":"object"})", "jsonschema"});
  ChannelSpec latched{"/latched", "json", "palpate_test/Latched", R"({"type":"object"})", "jsonschema"};
  latched.latched = true;
  const uint32_t latched_id = server.add_channel(latched);
  const std::string once = R"({"once":true})";
  server.publish(latched_id, kEpochNs, reinterpret_cast<const uint8_t*>(once.data()), once.size());
  std::cout << "port " << server.port() << std::endl;

  PublishCost cost;
  std::atomic<bool> running{true};
  std::thread publisher([&] {
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1 / rate_hz));
    auto next = Clock::now();
    for (uint64_t n = 0; running.load(); ++n) {
      next += period;
      std::this_thread::sleep_until(next);
      const uint64_t stamp_ns = kEpochNs + n * 1'000'000ull;
      const auto cdr = point_cdr(static_cast<double>(n), static_cast<double>(n) / 2);
      const std::string json = "{\"n\":" + std::to_string(n) + "}";
      std::string bulk;
      if (n % 5 == 0) {
        bulk = "{\"n\":" + std::to_string(n) + ",\"pad\":\"";
        bulk.append(kBulkBytes - bulk.size() - 2, 'x');
        bulk += "\"}";
      }
      const long switches_before = voluntary_switches();
      const auto start = Clock::now();
      server.publish(cdr_id, stamp_ns, cdr.data(), cdr.size());
      server.publish(json_id, stamp_ns, reinterpret_cast<const uint8_t*>(json.data()), json.size());
      if (!bulk.empty()) server.publish(bulk_id, stamp_ns, reinterpret_cast<const uint8_t*>(bulk.data()), bulk.size());
      const auto spent_ns = static_cast<uint64_t>(std::chrono::nanoseconds(Clock::now() - start).count());
      const bool slept = voluntary_switches() != switches_before;
      std::lock_guard lock(cost.mutex);
      cost.slept += slept ? 1 : 0;
      ++cost.rounds;
      cost.calls += bulk.empty() ? 2 : 3;
      cost.total_ns += spent_ns;
      cost.max_ns = std::max(cost.max_ns, spent_ns);
    }
  });

  uint32_t dynamic_id = 0;
  std::string command;
  bool quit = false;
  while (!quit && std::getline(std::cin, command)) {
    if (command == "quit") {
      quit = true;
    } else if (command == "add") {
      dynamic_id = server.add_channel({"/dynamic", "json", "palpate_test/Dynamic", R"({"type":"object"})", "jsonschema"});
      std::cout << "added " << dynamic_id << std::endl;
    } else if (command == "remove") {
      server.remove_channel(dynamic_id);
      std::cout << "removed " << dynamic_id << std::endl;
    } else if (command == "stats") {
      const ServerStats stats = server.stats();
      nlohmann::json out = {{"refused_clients", stats.refused_clients}};
      out["clients"] = nlohmann::json::array();
      for (const ClientStats& client : stats.clients) {
        out["clients"].push_back({{"remote", client.remote}, {"subscriptions", client.subscriptions},
                                  {"sent", client.sent_messages}, {"dropped", client.dropped_messages},
                                  {"errors", client.errors}});
      }
      out["channels"] = nlohmann::json::array();
      for (const auto& [id, spec] : stats.channels) out["channels"].push_back({{"id", id}, {"topic", spec.topic}});
      {
        std::lock_guard lock(cost.mutex);
        out["publish"] = {{"calls", cost.calls}, {"max_ns", cost.max_ns}, {"slept", cost.slept}, {"rounds", cost.rounds},
                          {"mean_ns", cost.calls ? cost.total_ns / cost.calls : 0}};
      }
      {
        std::lock_guard lock(events_mutex);
        out["first_subscriber"] = first_events;
        out["last_unsubscriber"] = last_events;
      }
      out["has_subscribers"] = {{"cdr", server.has_subscribers(cdr_id)}, {"json", server.has_subscribers(json_id)}};
      std::cout << out.dump() << std::endl;
    } else if (!command.empty()) {
      std::cout << "unknown command" << std::endl;
    }
  }
  if (!quit) ::pause();
  running = false;
  publisher.join();
  return 0;
}
