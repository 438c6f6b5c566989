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
  return options;
}

std::string ros_type_name(const std::string& dds_name) {
  std::string s = dds_name;
  const std::string mid = "::msg::dds_::";
  if (const auto at = s.find(mid); at != std::string::npos) s.replace(at, mid.size(), "/msg/");
  if (!s.empty() && s.back() == '_') s.pop_back();
  return s;
}

namespace {

nlohmann::json port_json(const std::string& port, const std::string& topic, const std::string& dds_type,
                         bool output, const std::string& qos, CallbackKind callback) {
  nlohmann::json j{{"port", port}, {"topic", topic}, {"type", dds_type}, {"ros_type", ros_type_name(dds_type)},
                   {"direction", output ? "out" : "in"}, {"qos", qos}};
  if (!output) j["callback"] = to_string(callback);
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
      j["ports"].push_back(port_json(p.name, p.topic, p.type_name, p.output, p.qos_profile, p.callback));
    for (const auto& p : component->parameters().specs())
      j["parameters"].push_back({{"name", p.name}, {"type", p.type}, {"unit", p.unit}, {"bounds", bounds(p)},
                                 {"default", p.default_value}, {"description", p.description}});
    out["components"].push_back(std::move(j));
  }
  const auto& status = qos->for_topic(kStatusTopic, "default");
  out["container_ports"] = nlohmann::json::array(
      {port_json("status", kStatusTopic, dds::type_support<palpate_msgs::msg::dds_::ComponentStatus_>().dds_name,
                 true, status.name, CallbackKind::none)});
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
