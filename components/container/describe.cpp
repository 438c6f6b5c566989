#include "describe.hpp"

#include <palpate/msgs.hpp>

#include <iomanip>
#include <ostream>
#include <sstream>

namespace palpate {

dds::ParticipantOptions describe_participant_options(dds::ParticipantOptions options) {
  options.domain_id = 232;  // the last valid id; no palpate graph or test uses it
  options.transport = dds::Transport::loopback;
  options.shared_memory = false;
  // Unsecured: describing a graph is how its permissions are made (palpate security
  // create-permissions), so it cannot need them.
  options.enclave.clear();
  return options;
}

namespace {

nlohmann::json port_json(const PortInfo& p) {
  nlohmann::json j{{"port", p.name},          {"topic", p.topic},   {"type", p.type_name},
                   {"ros_type", p.ros_type_name}, {"direction", p.output ? "out" : "in"}, {"qos", p.qos_profile}};
  if (!p.output) j["callback"] = to_string(p.callback);
  return j;
}

std::string bounds(const ParameterSpec& p) {
  if (p.type == "double" || p.type == "int" || p.type == "double[]") {
    std::ostringstream s;
    s << "[" << p.min << ", " << p.max << "]";
    return s.str();
  }
  std::string c;
  for (const auto& x : p.choices) c += (c.empty() ? "" : "|") + x;
  return c;
}

}  // namespace

nlohmann::json describe(const ProcessSpec& spec, const std::shared_ptr<dds::QosConfig>& qos,
                        const dds::ParticipantOptions& options) {
  auto participant = dds::Participant::create(options);
  nlohmann::json out{{"process", spec.process}, {"components", nlohmann::json::array()}};
  for (const auto& c : spec.components) {
    auto component = create_component(context_from(c, spec.process, participant, qos));
    try {
      component->configure();
    } catch (const std::exception& e) {
      throw std::runtime_error(c.type + " '" + c.name + "' does not configure: " + e.what());
    }
    nlohmann::json j{{"name", c.name}, {"type", c.type}, {"ports", nlohmann::json::array()},
                     {"parameters", nlohmann::json::array()}};
    for (const auto& p : component->ports())
      j["ports"].push_back(port_json(p));
    for (const auto& p : component->parameters().specs())
      j["parameters"].push_back({{"name", p.name}, {"type", p.type}, {"unit", p.unit}, {"bounds", bounds(p)},
                                 {"default", p.default_value}, {"description", p.description}});
    out["components"].push_back(std::move(j));
  }
  const auto& status = qos->for_topic(kStatusTopic, "default");
  const dds::TypeSupport& status_type = dds::type_support<palpate_msgs::msg::dds_::ComponentStatus_>();
  out["container_ports"] = nlohmann::json::array(
      {port_json({"status", kStatusTopic, status_type.dds_name, status_type.ros_name, true, status.name,
                  CallbackKind::none, {}})});
  return out;
}

void print_description(const nlohmann::json& d, bool as_json, std::ostream& out) {
  if (as_json) {
    out << d.dump(2) << "\n";
    return;
  }
  for (const auto& c : d["components"]) {
    out << c["type"].get<std::string>() << "\n  ports (default topics; a graph's remap: renames them by port):\n";
    for (const auto& p : c["ports"])
      out << "    " << std::left << std::setw(16) << p["port"].get<std::string>() << std::setw(4)
          << p["direction"].get<std::string>() << std::setw(28) << p["topic"].get<std::string>() << std::setw(36)
          << p["ros_type"].get<std::string>() << std::setw(18) << p["qos"].get<std::string>()
          << (p.contains("callback") ? p["callback"].get<std::string>() : "") << "\n";
    out << "  parameters:\n";
    for (const auto& p : c["parameters"]) {
      out << "    " << std::left << std::setw(22) << p["name"].get<std::string>() << std::setw(9)
          << p["type"].get<std::string>() << std::setw(8) << p["unit"].get<std::string>() << std::setw(22)
          << p["bounds"].get<std::string>() << "default " << p["default"].get<std::string>() << "  — "
          << p["description"].get<std::string>() << "\n";
    }
    out << "\n";
  }
}

}  // namespace palpate
