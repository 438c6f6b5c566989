// palpate_container: runs components in one process, sharing one DDS participant.
//
//   palpate_container --graph FILE --process NAME [--backend B] [--domain N] [--qos FILE]
//       the components of process NAME in a graph file (what bringup/launch runs)
//   palpate_container --component TYPE [--name N] [--params FILE] [--backend B] ...
//       one component alone
//   palpate_container --list
//       the registered component types
//
// Every component publishes its ComponentStatus on /palpate/status once a second.
// Exits 0 on SIGINT/SIGTERM after deactivating everything, 2 on a configuration error.
#include <palpate/component.hpp>
#include <palpate/msgs.hpp>
#include <palpate/stamp.hpp>

#include <yaml-cpp/yaml.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <thread>

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Args {
  std::string graph, process, component, name, params, qos, backend;
  int domain = -1;
  bool list = false;
  double duration_s = 0;
};

[[noreturn]] void usage_error(const std::string& what) {
  std::cerr << "palpate_container: " << what << "\n"
            << "usage: palpate_container --graph FILE --process NAME | --component TYPE [--name N] "
               "[--params FILE] | --list   [--backend fastdds|cyclonedds] [--domain N] [--qos FILE] "
               "[--duration S]\n";
  std::exit(2);
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(k + " needs a value");
      return argv[++i];
    };
    if (k == "--graph") a.graph = value();
    else if (k == "--process") a.process = value();
    else if (k == "--component") a.component = value();
    else if (k == "--name") a.name = value();
    else if (k == "--params") a.params = value();
    else if (k == "--qos") a.qos = value();
    else if (k == "--backend") a.backend = value();
    else if (k == "--domain") a.domain = std::atoi(value().c_str());
    else if (k == "--duration") a.duration_s = std::atof(value().c_str());
    else if (k == "--list") a.list = true;
    else usage_error("unknown option " + k);
  }
  return a;
}

std::string default_qos_file() {
  if (const char* e = std::getenv("PALPATE_QOS_FILE"); e && *e) return e;
  return std::string(PALPATE_SOURCE_DIR) + "/config/qos.yaml";
}

palpate::ComponentContext context_from(const YAML::Node& c, const std::string& process,
                                       const std::shared_ptr<palpate::dds::Participant>& participant,
                                       const std::shared_ptr<palpate::dds::QosConfig>& qos) {
  palpate::ComponentContext ctx;
  if (!c["type"] || !c["name"]) throw std::runtime_error("a component needs 'type' and 'name'");
  ctx.type = c["type"].as<std::string>();
  ctx.name = c["name"].as<std::string>();
  ctx.process = process;
  ctx.participant = participant;
  ctx.qos = qos;
  ctx.parameters = c["parameters"] ? YAML::Clone(c["parameters"]) : YAML::Node(YAML::NodeType::Map);
  if (const YAML::Node r = c["remap"]) {
    if (!r.IsMap()) throw std::runtime_error(ctx.name + ": remap must be a mapping port: topic");
    for (const auto& kv : r) ctx.remap[kv.first.as<std::string>()] = kv.second.as<std::string>();
  }
  for (const auto& kv : c) {
    const std::string key = kv.first.as<std::string>();
    if (key != "type" && key != "name" && key != "parameters" && key != "remap")
      throw std::runtime_error(ctx.name + ": unknown component key '" + key +
                               "' (expected type, name, parameters, remap)");
  }
  return ctx;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace palpate;
  const Args args = parse(argc, argv);
  if (args.list) {
    for (const auto& t : registered_components()) std::cout << t << "\n";
    return 0;
  }
  if (args.graph.empty() == args.component.empty())
    usage_error("give either --graph FILE --process NAME or --component TYPE");

  std::vector<std::unique_ptr<Component>> components;
  std::shared_ptr<dds::Participant> participant;
  try {
    auto qos = std::make_shared<dds::QosConfig>(
        dds::QosConfig::load_file(args.qos.empty() ? default_qos_file() : args.qos));
    // Transport from the QoS file, then the environment, then the command line.
    dds::ParticipantOptions base;
    base.transport = dds::parse_transport(qos->transport_kind());
    base.shared_memory = qos->shared_memory();
    dds::ParticipantOptions opts = dds::options_from_env(base);
    if (!args.backend.empty()) opts.backend = dds::parse_backend(args.backend);
    if (args.domain >= 0) opts.domain_id = args.domain;

    std::vector<YAML::Node> specs;
    std::string process = args.process;
    if (!args.graph.empty()) {
      if (process.empty()) usage_error("--graph needs --process");
      const YAML::Node graph = YAML::LoadFile(args.graph);
      bool found = false;
      for (const auto& p : graph["processes"]) {
        if (p["name"] && p["name"].as<std::string>() == process) {
          found = true;
          for (const auto& c : p["components"]) specs.push_back(c);
          if (const YAML::Node o = p["qos_overrides"])
            for (const auto& kv : o) qos->assign(kv.first.as<std::string>(), kv.second.as<std::string>());
        }
      }
      if (!found) throw std::runtime_error(args.graph + ": no process named '" + process + "'");
    } else {
      YAML::Node c;
      c["type"] = args.component;
      c["name"] = args.name.empty() ? args.component.substr(args.component.rfind(':') + 1) : args.name;
      if (!args.params.empty()) c["parameters"] = YAML::LoadFile(args.params);
      specs.push_back(c);
      if (process.empty()) process = c["name"].as<std::string>();
    }
    opts.name = process;
    participant = dds::Participant::create(opts);
    for (const auto& c : specs) components.push_back(create_component(context_from(c, process, participant, qos)));
    for (auto& c : components) c->configure();
  } catch (const std::exception& e) {
    std::cerr << "palpate_container: error: " << e.what() << "\n";
    return 2;
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    for (auto& c : components) c->activate();
  } catch (const std::exception& e) {
    std::cerr << "palpate_container: error on activate: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "palpate_container: " << components.size() << " component(s) active on "
            << dds::to_string(participant->backend()) << " domain " << participant->options().domain_id << "\n";

  // Status of every component, once a second, on one topic.
  dds::Publisher<palpate_msgs::msg::dds_::ComponentStatus_> status_pub(
      *participant, "/palpate/status", dds::ros2_default());
  palpate_msgs::msg::dds_::ComponentStatus_ status;
  // Incompatible QoS silently stops data in DDS; say so, once per new event, per port.
  std::map<std::string, uint64_t> incompatible_reported;
  auto report_qos = [&](const Component& c) {
    for (const auto& port : c.ports()) {
      if (!port.status) continue;
      const dds::EndpointStatus st = port.status();
      uint64_t& seen = incompatible_reported[c.context().name + "/" + port.name];
      if (st.incompatible_qos > seen) {
        seen = st.incompatible_qos;
        std::cerr << "palpate_container: incompatible QoS on " << port.topic << " (" << c.context().name
                  << "." << port.name << ", " << (port.output ? "writer" : "reader") << " profile '"
                  << port.qos_profile << "'): policy " << st.last_incompatible_policy << ", "
                  << st.incompatible_qos << " event(s)" << std::endl;
      }
    }
  };
  const auto start = std::chrono::steady_clock::now();
  auto next_status = start;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const auto now = std::chrono::steady_clock::now();
    if (args.duration_s > 0 && now - start > std::chrono::duration<double>(args.duration_s)) break;
    if (now < next_status) continue;
    next_status = now + std::chrono::seconds(1);
    for (auto& c : components) {
      report_qos(*c);
      const ComponentFigures f = c->figures();
      const int64_t t = dds::now_ns();
      set_time(status.header().stamp(), t);
      status.name(c->context().name);
      status.component_type(c->context().type);
      status.process(c->context().process);
      status.state(to_string(c->state()));
      status.rate_target_hz(f.rate_target_hz);
      status.rate_measured_hz(f.rate_measured_hz);
      status.cycles(f.cycles);
      status.deadline_misses(f.deadline_misses);
      status.period_max_s(f.period_max_s);
      status.latency_median_s(f.latency_median_s);
      status.latency_p99_s(f.latency_p99_s);
      status.last_error(f.last_error);
      status_pub.publish(status);
    }
  }
  for (auto& c : components) c->deactivate();
  components.clear();
  std::cerr << "palpate_container: stopped\n";
  return 0;
}
