// palpate_latency_bench: round-trip latency of a 7-joint JointState through palpate's DDS
// layer and through the same vendor's raw API (no palpate code on the path), in one run.
//
//   palpate_latency_bench [--samples N] [--domain D] [--only BACKEND]   (--help: every option)
//
// For each backend (Fast DDS, Cyclone DDS), placement (intra-process: ping and pong share a
// participant, as components in one container do; inter-process: the pong is a child
// process) and rate (1 kHz, and flat out: the next ping leaves from the reply callback),
// a ping publishes on <prefix>/ping, the pong republishes each sample on <prefix>/pong, and
// the ping records send → reply. Both paths use best-effort, keep-last-1, volatile QoS, the
// loopback transport, and the receive-thread callbacks of the vendor. Prints median, p99,
// p99.9 in µs and palpate's overhead over raw for the median. Then the secured rows: palpate's
// layer between two processes with DDS-Security (a keystore made for the run, the governance
// of docs/security.md) against the same unsecured, and the cost for the median.
#include <palpate/dds/participant.hpp>
#include <palpate/msgs.hpp>

#include "sensor_msgs/msg/JointStatePubSubTypes.h"

#include <palpate/security/keystore.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <filesystem>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <palpate/dds/fastdds_qos.hpp>

#include <palpate/base/command_line.hpp>

#include "raw_cyclone.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace {

using JointState = sensor_msgs::msg::dds_::JointState_;
namespace fdds = eprosima::fastdds::dds;
using ReplyFn = std::function<void(int64_t sent_ns)>;

int64_t steady_ns() { return palpate::dds::steady_ns(); }

palpate::dds::QosProfile bench_qos() {
  palpate::dds::QosProfile q = palpate::dds::ros2_sensor_data();
  q.name = "bench";
  q.depth = 1;
  return q;
}

JointState make_sample() {
  JointState js;
  js.header().frame_id("MTMR_base");
  for (int i = 0; i < 7; ++i) js.name().push_back("joint_" + std::to_string(i + 1));
  js.position().assign(7, 0.1);
  js.velocity().assign(7, 0.2);
  js.effort().assign(7, 0.3);
  return js;
}

void stamp(JointState& js, int64_t t) {
  js.header().stamp().sec(static_cast<int32_t>(t / 1000000000));
  js.header().stamp().nanosec(static_cast<uint32_t>(t % 1000000000));
}
int64_t stamp_of(const JointState& js) {
  return int64_t(js.header().stamp().sec()) * 1000000000LL + js.header().stamp().nanosec();
}

/// One side of a ping-pong: `send(t)` publishes a sample stamped t; replies call on_reply.
class Side {
 public:
  virtual ~Side() = default;
  virtual void send(int64_t t_ns) = 0;
  ReplyFn on_reply;
};

// ---------------- palpate path ----------------

class PalpatePing : public Side {
 public:
  PalpatePing(palpate::dds::Participant& p, const std::string& prefix)
      : pub_(p, prefix + "/ping", bench_qos()),
        sub_(p, prefix + "/pong", bench_qos(),
             [this](const JointState& js, const palpate::dds::SampleInfo&) {
               if (on_reply) on_reply(stamp_of(js));
             }),
        sample_(make_sample()) {}
  void send(int64_t t) override {
    stamp(sample_, t);
    pub_.publish(sample_);
  }

 private:
  palpate::dds::Publisher<JointState> pub_;
  palpate::dds::Subscription<JointState> sub_;
  JointState sample_;
};

class PalpatePong {
 public:
  PalpatePong(palpate::dds::Participant& p, const std::string& prefix)
      : pub_(p, prefix + "/pong", bench_qos()),
        sub_(p, prefix + "/ping", bench_qos(),
             [this](const JointState& js, const palpate::dds::SampleInfo&) { pub_.publish(js); }) {}

 private:
  palpate::dds::Publisher<JointState> pub_;
  palpate::dds::Subscription<JointState> sub_;
};

// ---------------- raw Fast DDS path ----------------

/// A raw Fast DDS participant configured like palpate's loopback transport.
fdds::DomainParticipant* raw_fast_participant(int domain) {
  palpate::dds::ParticipantOptions o;
  o.name = "raw_fastdds";
  return fdds::DomainParticipantFactory::get_instance()->create_participant(domain,
                                                                           palpate::dds::fastdds_participant_qos(o));
}

class RawFastEndpoint : public fdds::DataReaderListener {
 public:
  RawFastEndpoint(fdds::DomainParticipant* p, const std::string& out, const std::string& in,
                  std::function<void(JointState&)> handler)
      : p_(p), handler_(std::move(handler)) {
    type_.register_type(p_);
    out_topic_ = find_or_create(out);
    in_topic_ = find_or_create(in);
    pub_ = p_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    sub_ = p_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    wq.history().depth = 1;
    wq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    wq.data_sharing().off();
    writer_ = pub_->create_datawriter(out_topic_, wq);
    fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    rq.history().depth = 1;
    rq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    rq.data_sharing().off();
    reader_ = sub_->create_datareader(in_topic_, rq, this);
  }
  ~RawFastEndpoint() override {
    reader_->set_listener(nullptr);
    sub_->delete_datareader(reader_);
    pub_->delete_datawriter(writer_);
    p_->delete_subscriber(sub_);
    p_->delete_publisher(pub_);
  }
  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (r->take_next_sample(&rx_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      if (info.valid_data) handler_(rx_);
  }
  void write(JointState& js) { writer_->write(&js); }

 private:
  fdds::Topic* find_or_create(const std::string& ros) {
    const std::string name = palpate::dds::dds_topic_name(ros);
    if (auto* d = p_->find_topic(name, eprosima::fastrtps::Duration_t(0, 0))) return d;
    return p_->create_topic(name, type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  }
  fdds::DomainParticipant* p_;
  fdds::TypeSupport type_{new sensor_msgs::msg::dds_::JointState_PubSubType()};
  fdds::Topic* out_topic_ = nullptr;
  fdds::Topic* in_topic_ = nullptr;
  fdds::Publisher* pub_ = nullptr;
  fdds::Subscriber* sub_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  std::function<void(JointState&)> handler_;
  JointState rx_;
};

class RawFastPing : public Side {
 public:
  RawFastPing(fdds::DomainParticipant* p, const std::string& prefix)
      : ep_(p, prefix + "/ping", prefix + "/pong", [this](JointState& js) {
          if (on_reply) on_reply(stamp_of(js));
        }),
        sample_(make_sample()) {}
  void send(int64_t t) override {
    stamp(sample_, t);
    ep_.write(sample_);
  }

 private:
  RawFastEndpoint ep_;
  JointState sample_;
};

class RawFastPong {
 public:
  RawFastPong(fdds::DomainParticipant* p, const std::string& prefix)
      : ep_(p, prefix + "/pong", prefix + "/ping", [this](JointState& js) { ep_.write(js); }) {}

 private:
  RawFastEndpoint ep_;
};

// ---------------- raw Cyclone path (raw_cyclone.c) ----------------

class RawCyclonePing : public Side {
 public:
  RawCyclonePing(int domain, const std::string& prefix)
      : h_(raw_cyclone_ping_create(domain, palpate::dds::dds_topic_name(prefix + "/ping").c_str(),
                                   palpate::dds::dds_topic_name(prefix + "/pong").c_str(), &RawCyclonePing::reply,
                                   this)) {}
  ~RawCyclonePing() override { raw_cyclone_ping_destroy(h_); }
  void send(int64_t t) override { raw_cyclone_ping_send(h_, t); }

 private:
  static void reply(int64_t sent, void* arg) {
    auto* self = static_cast<RawCyclonePing*>(arg);
    if (self->on_reply) self->on_reply(sent);
  }
  void* h_;
};

class RawCyclonePong {
 public:
  RawCyclonePong(int domain, const std::string& prefix)
      : h_(raw_cyclone_pong_create(domain, palpate::dds::dds_topic_name(prefix + "/ping").c_str(),
                                   palpate::dds::dds_topic_name(prefix + "/pong").c_str())) {}
  ~RawCyclonePong() { raw_cyclone_pong_destroy(h_); }

 private:
  void* h_;
};

// ---------------- the measurement ----------------

struct Config {
  palpate::dds::Backend backend;
  bool raw;
  bool inter;
  double rate_hz;  // 0: flat out
  std::string keystore = "";  // palpate path only: DDS-Security, the ping as kPingEnclave and the
                              // pong as kPongEnclave (an identity each: Cyclone refuses a remote
                              // participant with its own identity)
};

constexpr const char* kPingEnclave = "/bench/ping";
constexpr const char* kPongEnclave = "/bench/pong";

/// A participant of palpate's layer, secured with `enclave_dir`'s files if it is not empty.
std::shared_ptr<palpate::dds::Participant> palpate_participant(palpate::dds::Backend backend, int domain,
                                                              const std::string& enclave_dir) {
  palpate::dds::ParticipantOptions o;
  o.backend = backend;
  o.domain_id = domain;
  if (!enclave_dir.empty()) {
    o.enclave = enclave_dir;  // (named in messages only)
    o.security_files = palpate::security::enclave_files(enclave_dir);
  }
  return palpate::dds::Participant::create(o);
}

struct Result {
  double median_us = NAN, p99_us = NAN, p999_us = NAN;
  size_t n = 0;
  size_t lost = 0;
  std::vector<double> rtt_us;  // sorted

  void summarize() {
    std::sort(rtt_us.begin(), rtt_us.end());
    n = rtt_us.size();
    if (n == 0) return;
    median_us = rtt_us[n / 2];
    p99_us = rtt_us[std::min(n - 1, static_cast<size_t>(n * 0.99))];
    p999_us = rtt_us[std::min(n - 1, static_cast<size_t>(n * 0.999))];
  }
  void add(const Result& o) {
    rtt_us.insert(rtt_us.end(), o.rtt_us.begin(), o.rtt_us.end());
    lost += o.lost;
    summarize();
  }
};

/// Drives `ping` and records round trips; the pong side is already running.
Result measure(Side& ping, size_t samples, double rate_hz) {
  std::vector<double> rtt_us(samples + 1000);
  std::atomic<size_t> count{0};
  std::atomic<bool> done{false};
  std::atomic<uint64_t> replies{0};
  const size_t warmup = 200;
  ping.on_reply = [&](int64_t sent) {
    const int64_t now = steady_ns();
    const size_t i = count.fetch_add(1, std::memory_order_relaxed);
    if (i >= warmup && i - warmup < samples) rtt_us[i - warmup] = (now - sent) * 1e-3;
    if (i + 1 >= samples + warmup) done = true;
    replies.fetch_add(1, std::memory_order_release);
  };
  // Wait until the pong answers (discovery), resending every 20 ms.
  const int64_t give_up = steady_ns() + 20LL * 1000000000LL;
  while (count.load() == 0 && steady_ns() < give_up) {
    ping.send(steady_ns());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  Result r;
  if (count.load() == 0) return r;
  const int64_t end_by = steady_ns() + static_cast<int64_t>((samples + warmup) * 5e6) + 5000000000LL;
  size_t sent = 0;
  if (rate_hz > 0) {
    const int64_t period = static_cast<int64_t>(1e9 / rate_hz);
    timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (!done && steady_ns() < end_by) {
      next.tv_nsec += period;
      while (next.tv_nsec >= 1000000000L) {
        next.tv_nsec -= 1000000000L;
        ++next.tv_sec;
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
      ping.send(steady_ns());
      ++sent;
    }
  } else {
    // Flat out: the next ping leaves as soon as the reply is seen. Sending from this thread
    // (not from the reply callback) avoids re-entering a vendor whose local delivery is
    // synchronous; the thread spins (with yield) so the hand-off costs little.
    while (!done && steady_ns() < end_by) {
      const uint64_t before = replies.load(std::memory_order_acquire);
      const int64_t t0 = steady_ns();
      ping.send(t0);
      while (replies.load(std::memory_order_acquire) == before && steady_ns() - t0 < 20000000LL)
        std::this_thread::yield();
      if (replies.load(std::memory_order_acquire) == before) ++r.lost;
    }
  }
  ping.on_reply = nullptr;
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const size_t n = std::min(samples, count.load() > warmup ? count.load() - warmup : 0);
  if (rate_hz > 0 && sent > count.load()) r.lost = sent - std::min(sent, count.load());
  r.rtt_us.assign(rtt_us.begin(), rtt_us.begin() + n);
  r.summarize();
  return r;
}

std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  buf[n > 0 ? n : 0] = 0;
  return buf;
}

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

/// Child mode: run one pong until SIGTERM.
int run_pong(palpate::dds::Backend backend, bool raw, int domain, const std::string& prefix,
             const std::string& enclave_dir) {
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  auto wait = [] {
    while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  };
  if (!raw) {
    auto p = palpate_participant(backend, domain, enclave_dir);
    PalpatePong pong(*p, prefix);
    wait();
  } else if (backend == palpate::dds::Backend::fast_dds) {
    auto* p = raw_fast_participant(domain);
    {
      RawFastPong pong(p, prefix);
      wait();
    }
    p->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(p);
  } else {
    RawCyclonePong pong(domain, prefix);
    wait();
  }
  return 0;
}

Result run_config(const Config& c, size_t samples, int domain, const std::string& prefix) {
  pid_t child = -1;
  if (c.inter) {
    child = fork();
    if (child == 0) {
      const std::string exe = self_exe();
      const std::string d = std::to_string(domain);
      const std::string enclave = c.keystore.empty() ? "-" : palpate::security::enclave_dir(c.keystore, kPongEnclave);
      execl(exe.c_str(), exe.c_str(), "--pong", palpate::dds::to_string(c.backend), c.raw ? "raw" : "palpate",
            d.c_str(), prefix.c_str(), enclave.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  Result r;
  if (!c.raw) {
    auto p = palpate_participant(c.backend, domain,
                                 c.keystore.empty() ? "" : palpate::security::enclave_dir(c.keystore, kPingEnclave));
    std::unique_ptr<PalpatePong> pong;
    if (!c.inter) pong = std::make_unique<PalpatePong>(*p, prefix);
    PalpatePing ping(*p, prefix);
    r = measure(ping, samples, c.rate_hz);
  } else if (c.backend == palpate::dds::Backend::fast_dds) {
    auto* p = raw_fast_participant(domain);
    {
      std::unique_ptr<RawFastPong> pong;
      if (!c.inter) pong = std::make_unique<RawFastPong>(p, prefix);
      RawFastPing ping(p, prefix);
      r = measure(ping, samples, c.rate_hz);
    }
    p->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(p);
  } else {
    // Intra-process: ping and pong in one process (Cyclone delivers locally between them).
    std::unique_ptr<RawCyclonePong> pong;
    if (!c.inter) pong = std::make_unique<RawCyclonePong>(domain, prefix);
    RawCyclonePing ping(domain, prefix);
    r = measure(ping, samples, c.rate_hz);
  }
  if (child > 0) {
    kill(child, SIGTERM);
    int st = 0;
    waitpid(child, &st, 0);
  }
  return r;
}

/// The cost of DDS-Security: palpate's layer between two processes, unsecured and secured with
/// the governance palpate makes (authentication, access control, every submessage encrypted),
/// alternated (plain, secured, secured, plain) like the table above.
bool secured_rows(size_t samples, int domain, const std::string& only) {
  namespace fs = std::filesystem;
  const std::string ks = (fs::temp_directory_path() / ("palpate_bench_keystore_" + std::to_string(getpid()))).string();
  palpate::security::create_keystore(ks);
  for (const char* name : {kPingEnclave, kPongEnclave}) {
    palpate::security::create_enclave(ks, name);
    palpate::security::write_permissions(ks, name, {{"*"}, {"*"}});
  }
  std::printf("\nDDS-Security: palpate's layer between two processes, secured vs unsecured, µs\n");
  std::printf("%-10s %-6s %-8s %-8s %9s %9s %9s %6s %10s\n", "backend", "place", "rate", "security", "median", "p99",
              "p99.9", "lost", "cost");
  bool ok = true;
  int index = 0;
  for (auto backend : {palpate::dds::Backend::fast_dds, palpate::dds::Backend::cyclone_dds}) {
    if (!only.empty() && only != palpate::dds::to_string(backend)) continue;
    for (double rate : {1000.0, 0.0}) {
      Result plain, secure;
      for (bool is_secure : {false, true, true, false}) {
        const std::string prefix = "/benchsec" + std::to_string(getpid()) + "_" + std::to_string(index++);
        const Result r = run_config({backend, false, true, rate, is_secure ? ks : ""},
                                    samples / 2, domain, prefix);
        ok = ok && r.n > 0;
        (is_secure ? secure : plain).add(r);
      }
      for (bool is_secure : {false, true}) {
        const Result& r = is_secure ? secure : plain;
        char cost[32] = "";
        if (is_secure && plain.n > 0 && r.n > 0)
          std::snprintf(cost, sizeof cost, "%+.1f%%", 100.0 * (r.median_us - plain.median_us) / plain.median_us);
        std::printf("%-10s %-6s %-8s %-8s %9.1f %9.1f %9.1f %6zu %10s\n", palpate::dds::to_string(backend), "inter",
                    rate > 0 ? "1kHz" : "flat", is_secure ? "secured" : "none", r.median_us, r.p99_us, r.p999_us, r.lost,
                    cost);
        std::fflush(stdout);
      }
    }
  }
  fs::remove_all(ks);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 7 && std::string(argv[1]) == "--pong")
    return run_pong(palpate::dds::parse_backend(argv[2]), std::string(argv[3]) == "raw", std::atoi(argv[4]), argv[5],
                    std::string(argv[6]) == "-" ? "" : argv[6]);
  size_t samples = 6000;
  int domain = 90;
  std::string only;
  std::string single;  // BACKEND:raw|palpate:intra|inter:flat|1khz — one run, no table
  CLI::App app{"palpate_latency_bench: JointState round trips through palpate's DDS layer vs the raw vendor APIs"};
  app.option_defaults()->always_capture_default();
  app.add_option("--samples", samples, "round trips per row (two runs of half, after a warm-up)")->check(CLI::PositiveNumber);
  app.add_option("--domain", domain, "DDS domain of the benchmark (the secured rows: the next one)")
      ->check(CLI::Range(0, 229));
  app.add_option("--only", only, "one backend only: fastdds | cyclonedds");
  bool secured = true;
  app.add_option("--secured", secured, "also the secured rows (DDS-Security, docs/security.md): palpate's layer "
                                       "secured vs unsecured, inter-process")
      ->capture_default_str();
  app.add_option("--config", single, "one run, no table: BACKEND:raw|palpate:intra|inter:flat|1khz (for callgrind)");
  if (const auto status = palpate::parse_command_line(app, argc, argv)) return *status;
  if (!single.empty()) {
    // One configuration, for instruction counting under callgrind (see bench/instructions.sh).
    std::vector<std::string> f;
    size_t pos = 0;
    while (pos <= single.size()) {
      const size_t colon = single.find(':', pos);
      f.push_back(single.substr(pos, colon == std::string::npos ? std::string::npos : colon - pos));
      if (colon == std::string::npos) break;
      pos = colon + 1;
    }
    if (f.size() != 4) {
      std::cerr << "--config needs BACKEND:PATH:PLACE:RATE\n";
      return 2;
    }
    const Config c{palpate::dds::parse_backend(f[0]), f[1] == "raw", f[2] == "inter", f[3] == "1khz" ? 1000.0 : 0.0};
    const Result r = run_config(c, samples, domain, "/bench" + std::to_string(getpid()));
    std::printf("%s: %zu round trips, median %.1f us\n", single.c_str(), r.n, r.median_us);
    return r.n > 0 ? 0 : 1;
  }
  std::printf("round trip of a 7-joint sensor_msgs/JointState, %zu samples per row (two runs of %zu after 200 warm-up each), µs\n",
              samples, samples / 2);
  std::printf("%-10s %-6s %-8s %-8s %9s %9s %9s %6s %10s\n", "backend", "place", "rate", "path", "median",
              "p99", "p99.9", "lost", "overhead");
  bool all_ok = true;
  int config_index = 0;
  for (auto backend : {palpate::dds::Backend::fast_dds, palpate::dds::Backend::cyclone_dds}) {
    if (!only.empty() && only != palpate::dds::to_string(backend)) continue;
    for (bool inter : {false, true}) {
      for (double rate : {1000.0, 0.0}) {
        // Raw and palpate alternate (raw, palpate, palpate, raw) and each row pools its two
        // runs, so slow drifts of this shared machine hit both paths alike.
        Result raw, ours;
        for (bool is_raw : {true, false, false, true}) {
          const std::string prefix = "/bench" + std::to_string(getpid()) + "_" + std::to_string(config_index++);
          const Result r = run_config({backend, is_raw, inter, rate}, samples / 2, domain, prefix);
          all_ok = all_ok && r.n > 0;
          (is_raw ? raw : ours).add(r);
        }
        for (bool is_raw : {true, false}) {
          const Result& r = is_raw ? raw : ours;
          char over[32] = "";
          if (!is_raw && raw.n > 0 && r.n > 0)
            std::snprintf(over, sizeof over, "%+.1f%%", 100.0 * (r.median_us - raw.median_us) / raw.median_us);
          std::printf("%-10s %-6s %-8s %-8s %9.1f %9.1f %9.1f %6zu %10s\n", palpate::dds::to_string(backend),
                      inter ? "inter" : "intra", rate > 0 ? "1kHz" : "flat", is_raw ? "raw" : "palpate",
                      r.median_us, r.p99_us, r.p999_us, r.lost, over);
          std::fflush(stdout);
        }
      }
    }
  }
  // On the next domain: the raw Cyclone rows configured this one for the process, unsecured.
  if (secured) all_ok = secured_rows(samples, domain + 1, only) && all_ok;
  return all_ok ? 0 : 1;
}
