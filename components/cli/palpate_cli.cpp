// palpate: inspect a running graph over DDS, on either vendor (in the spirit of `ros2 topic`).
//
//   palpate topic list              topics with type names and endpoint counts
//   palpate topic info TOPIC        endpoints of a topic: kind, vendor, QoS
//   palpate topic echo TOPIC [-n N] decoded samples of a known type, as YAML
//   palpate topic hz TOPIC          rate and period jitter, once a second
//   palpate topic pub TOPIC TYPE [YAML] [--rate HZ | --once] [--stamp] [--qos-profile P]
//                                   publish a sample given as YAML fields, like `ros2 topic pub`
//                                   (`palpate topic pub /footpedals/clutch sensor_msgs/msg/Joy
//                                   '{buttons: [1]}' --once`)
//   palpate bag record|play|info    MCAP recordings (components/bag/README.md)
// `palpate --help` (and `palpate topic echo --help`) list every option with its default.
#include <palpate/dds/generic.hpp>
#include <palpate/msgs.hpp>

#include <palpate/bag/bag_command.hpp>
#include <palpate/security/security_command.hpp>
#include <palpate/base/command_line.hpp>
#include <palpate/base/data_path.hpp>
#include <palpate/dds/qos.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

using namespace palpate;

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Args {
  std::string command, topic, backend;
  int domain = -1;
  double wait_s = 1.5;
  double duration_s = 0;
  long count = 0;
  // pub
  std::string type, values, qos_profile;
  double rate_hz = 1;
  bool once = false, stamp = false;
};

void sleep_s(double s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(s);
  while (!g_stop && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

std::string qos_text(const dds::QosProfile& q) {
  std::ostringstream s;
  s << to_string(q.reliability) << ", " << to_string(q.durability);
  if (q.deadline_s > 0) s << ", deadline " << q.deadline_s * 1e3 << " ms";
  if (q.lease_s > 0) s << ", lease " << q.lease_s * 1e3 << " ms";
  return s.str();
}

/// The type name writers (else readers) of `topic` announce; waits up to `wait_s`.
std::string discover_type(dds::Participant& p, const std::string& topic, double wait_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(std::max(wait_s, 3.0));
  while (!g_stop) {
    std::string any;
    for (const auto& e : p.endpoints()) {
      if (e.topic != topic || e.local) continue;
      if (e.kind == dds::EndpointInfo::Kind::writer) return e.type_name;
      any = e.type_name;
    }
    if (!any.empty() && std::chrono::steady_clock::now() > end) return any;
    if (std::chrono::steady_clock::now() > end) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return "";
}

/// A reader QoS that matches any writer: best effort, volatile, no deadline.
dds::QosProfile permissive() {
  dds::QosProfile q = dds::ros2_sensor_data();
  q.name = "palpate_cli";
  q.depth = 100;
  return q;
}

int topic_list(dds::Participant& p, const Args& a) {
  sleep_s(a.wait_s);
  struct Row { std::string type; int writers = 0, readers = 0; };
  std::map<std::string, Row> rows;
  for (const auto& e : p.endpoints()) {
    if (e.local) continue;
    Row& r = rows[e.topic];
    if (r.type.empty()) r.type = e.type_name;
    (e.kind == dds::EndpointInfo::Kind::writer ? r.writers : r.readers)++;
  }
  for (const auto& [topic, r] : rows)
    std::cout << topic << "  [" << r.type << "]  writers: " << r.writers << "  readers: " << r.readers << "\n";
  return 0;
}

int topic_info(dds::Participant& p, const Args& a, const std::string& topic) {
  sleep_s(a.wait_s);
  int n = 0;
  for (const auto& e : p.endpoints()) {
    if (e.topic != topic || e.local) continue;
    ++n;
    std::cout << (e.kind == dds::EndpointInfo::Kind::writer ? "writer" : "reader") << "  " << e.guid
              << "\n  type: " << e.type_name << "\n  dds topic: " << e.dds_topic << "\n  vendor: " << e.vendor
              << "\n  qos: " << qos_text(e.qos) << "\n";
  }
  if (n == 0) {
    std::cerr << "palpate: no endpoints on " << topic << "\n";
    return 1;
  }
  return 0;
}

int topic_echo(dds::Participant& p, const Args& a, const std::string& topic) {
  const std::string type = a.type.empty() ? discover_type(p, topic, a.wait_s) : a.type;
  if (type.empty()) {
    std::cerr << "palpate: no endpoint on " << topic << " found\n";
    return 1;
  }
  const dds::TypeEntry* entry = msgs::find_type(type);
  if (!entry) {
    std::cerr << "palpate: type " << type << " of " << topic << " is not one of palpate's IDL types\n";
    return 1;
  }
  std::mutex m;
  long printed = 0;
  dds::GenericSubscription sub(p, topic, *entry->support, permissive(),
                               [&](const void* sample, const uint8_t*, size_t, const dds::SampleInfo&) {
                                 std::lock_guard<std::mutex> lock(m);
                                 if (a.count > 0 && printed >= a.count) return;
                                 entry->print_yaml(std::cout, sample);
                                 std::cout << "---" << std::endl;
                                 if (++printed == a.count) g_stop = true;
                               });
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (a.duration_s > 0 && std::chrono::steady_clock::now() - start > std::chrono::duration<double>(a.duration_s)) break;
  }
  return 0;
}

/// The sample `a.values` describes, for `entry`'s type; `stamp_ns` > 0: header.stamp set to it.
/// Throws std::invalid_argument naming the field that is wrong.
void fill_from_yaml(const dds::TypeEntry& entry, const Args& a, int64_t stamp_ns, dds::DynamicSample& sample) {
  std::string text = a.values;
  if (stamp_ns > 0) {
    YAML::Node node = text.empty() ? YAML::Node(YAML::NodeType::Map) : YAML::Load(text);
    if (!node.IsMap()) throw std::invalid_argument("the sample: --stamp needs a mapping of fields");
    node["header"]["stamp"]["sec"] = stamp_ns / 1000000000;
    node["header"]["stamp"]["nanosec"] = stamp_ns % 1000000000;
    text = YAML::Dump(node);
  }
  // In place: the same fields every time, so nothing of an earlier fill is left over.
  msgs::sample_from_yaml(entry.support->dds_name, text, sample.get());
}

int topic_pub(dds::Participant& p, const Args& a) {
  const dds::TypeEntry* entry = msgs::find_type(a.type);
  if (!entry) {
    std::cerr << "palpate: type " << a.type << " is not one of palpate's IDL types (e.g. sensor_msgs/msg/Joy)\n";
    return 2;
  }
  dds::DynamicSample sample(*entry->support);
  const auto now_ns = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  };
  try {
    fill_from_yaml(*entry, a, a.stamp ? now_ns() : 0, sample);  // before any DDS: a bad sample says so at once
  } catch (const std::exception& e) {
    std::cerr << "palpate: " << a.type << ": " << e.what() << "\n";
    return 2;
  }
  const dds::QosConfig qos = dds::QosConfig::load_file(data_dir() + "/config/qos.yaml");
  const dds::QosProfile& profile = a.qos_profile.empty() ? qos.for_topic(a.topic, "default") : qos.profile(a.qos_profile);
  dds::GenericPublisher pub(p, a.topic, *entry->support, profile);
  // Like `ros2 topic pub --once`, wait (up to --wait) for a reader, so the one sample is not lost.
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop && pub.matched() == 0 &&
         std::chrono::steady_clock::now() - start < std::chrono::duration<double>(a.wait_s))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const long count = a.once ? 1 : a.count;
  const auto period = std::chrono::duration<double>(1.0 / a.rate_hz);
  auto next = std::chrono::steady_clock::now();
  long sent = 0;
  while (!g_stop) {
    if (a.stamp) fill_from_yaml(*entry, a, now_ns(), sample);
    pub.publish(sample.get());
    ++sent;
    if (count > 0 && sent >= count) break;
    if (a.duration_s > 0 && std::chrono::steady_clock::now() - start > std::chrono::duration<double>(a.duration_s)) break;
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  // A reliable writer's last samples may still be in flight (a reader that had not matched
  // this writer yet when they went out drops them and asks again after the next heartbeat):
  // wait until every reader has them, as ros2 topic pub --once would want to.
  if (profile.reliability == dds::Reliability::reliable && !pub.wait_for_acknowledgments(5.0))
    std::cerr << "palpate: not every reader acknowledged within 5 s\n";
  std::cout << "published " << sent << " sample(s) of " << entry->support->ros_name << " on " << a.topic << " to "
            << pub.matched() << " reader(s)\n";
  return 0;
}

int topic_hz(dds::Participant& p, const Args& a, const std::string& topic) {
  const std::string type = discover_type(p, topic, a.wait_s);
  const dds::TypeEntry* entry = type.empty() ? nullptr : msgs::find_type(type);
  if (!entry) {
    std::cerr << "palpate: no known type on " << topic << (type.empty() ? "" : " (" + type + ")") << "\n";
    return 1;
  }
  std::mutex m;
  std::vector<int64_t> arrivals;
  dds::GenericSubscription sub(p, topic, *entry->support, permissive(),
                               [&](const void*, const uint8_t*, size_t, const dds::SampleInfo& info) {
                                 std::lock_guard<std::mutex> lock(m);
                                 arrivals.push_back(info.reception_steady_ns);
                               });
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop) {
    sleep_s(1.0);
    std::vector<int64_t> t;
    {
      std::lock_guard<std::mutex> lock(m);
      t.swap(arrivals);
    }
    if (t.size() < 2) {
      std::cout << topic << ": no samples" << std::endl;
    } else {
      std::vector<double> dt;
      for (size_t i = 1; i < t.size(); ++i) dt.push_back((t[i] - t[i - 1]) * 1e-9);
      double mean = 0;
      for (double d : dt) mean += d;
      mean /= dt.size();
      double var = 0;
      for (double d : dt) var += (d - mean) * (d - mean);
      const double sd = std::sqrt(var / dt.size());
      const auto [mn, mx] = std::minmax_element(dt.begin(), dt.end());
      std::cout << std::fixed << std::setprecision(1) << topic << ": rate " << 1.0 / mean << " Hz  period min "
                << *mn * 1e3 << std::setprecision(3) << " ms  max " << *mx * 1e3 << " ms  jitter (sd) "
                << sd * 1e3 << " ms  samples " << t.size() << std::endl;
    }
    if (a.duration_s > 0 && std::chrono::steady_clock::now() - start > std::chrono::duration<double>(a.duration_s)) break;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"palpate: inspect a running graph over DDS, on either vendor (in the spirit of `ros2 topic`)"};
  app.option_defaults()->always_capture_default();  // --help shows every default
  app.require_subcommand(1);
  app.fallthrough();
  app.add_option("--backend", a.backend, "DDS vendor: fastdds | cyclonedds (default: $PALPATE_DDS_BACKEND, else fastdds)");
  app.add_option("--domain", a.domain, "DDS domain id (default: $PALPATE_DOMAIN_ID, else 0)")->check(CLI::Range(0, 232));
  app.add_option("--wait", a.wait_s, "discovery time before answering, s")->check(CLI::NonNegativeNumber);
  app.add_option("--duration", a.duration_s, "stop echo/hz/pub after this many seconds (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("-n,--count", a.count, "echo, pub: stop after this many samples (0: no limit)")->check(CLI::NonNegativeNumber);
  CLI::App* topic = app.add_subcommand("topic", "topics of the graph");
  topic->require_subcommand(1);
  topic->fallthrough();
  topic->add_subcommand("list", "topics with type names and endpoint counts")->fallthrough();
  for (const auto& [name, help] : std::vector<std::pair<std::string, std::string>>{
           {"info", "endpoints of a topic: kind, vendor, QoS"},
           {"echo", "decoded samples of a known type, as YAML"},
           {"hz", "rate and period jitter, once a second"}}) {
    CLI::App* sub = topic->add_subcommand(name, help);
    sub->fallthrough();
    sub->add_option("TOPIC", a.topic, "ROS topic name, e.g. /MTMR/measured_js")->required();
    if (name == "echo")
      sub->add_option("TYPE", a.type, "its type, e.g. sensor_msgs/msg/JointState (default: from discovery)");
  }
  CLI::App* pub = topic->add_subcommand("pub", "publish a sample given as YAML fields (like ros2 topic pub)");
  pub->fallthrough();
  pub->add_option("TOPIC", a.topic, "ROS topic name, e.g. /footpedals/clutch")->required();
  pub->add_option("TYPE", a.type, "ROS or DDS type name, e.g. sensor_msgs/msg/Joy")->required();
  pub->add_option("VALUES", a.values, "the sample's fields as YAML, e.g. '{buttons: [1]}' (left out: defaults)");
  pub->add_option("-r,--rate", a.rate_hz, "samples per second")->check(CLI::Range(0.001, 10000.0));
  pub->add_flag("--once", a.once, "one sample, then exit");
  pub->add_flag("--stamp", a.stamp, "set header.stamp to the time of each sample");
  pub->add_option("--qos-profile", a.qos_profile,
                  "a profile of config/qos.yaml (default: the topic's there, else its default profile)");
  bag::BagCommand bag_command(app);
  security::SecurityCommand security_command(app);
  if (const auto status = palpate::parse_command_line(app, argc, argv)) return *status;
  if (bag_command.selected()) return bag_command.run(a.backend, a.domain);
  if (security_command.selected()) return security_command.run();
  for (CLI::App* sub : topic->get_subcommands()) a.command = sub->get_name();
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    dds::ParticipantOptions o = dds::options_from_env();
    if (!a.backend.empty()) o.backend = dds::parse_backend(a.backend);
    if (a.domain >= 0) o.domain_id = a.domain;
    o.name = "palpate_cli";
    auto p = dds::Participant::create(o);
    if (a.command == "list") return topic_list(*p, a);
    if (a.command == "pub") return topic_pub(*p, a);
    if (a.command == "info") return topic_info(*p, a, a.topic);
    if (a.command == "echo") return topic_echo(*p, a, a.topic);
    return topic_hz(*p, a, a.topic);
  } catch (const std::exception& e) {
    std::cerr << "palpate: error: " << e.what() << "\n";
    return 2;
  }
}
