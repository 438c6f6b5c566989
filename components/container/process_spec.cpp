#include "process_spec.hpp"

#include <palpate/base/data_path.hpp>

#include <cstdlib>
#include <stdexcept>

namespace palpate {
namespace {

/// A mapping key or a value that must be a string; a list or a mapping there is named, not a
/// yaml-cpp conversion error without the file.
std::string scalar(const YAML::Node& n, const std::string& what) {
  if (!n.IsScalar()) throw std::runtime_error(what + " must be a string");
  return n.Scalar();
}

std::map<std::string, std::string> string_map(const YAML::Node& n, const std::string& where) {
  std::map<std::string, std::string> out;
  if (!n || n.IsNull()) return out;
  if (!n.IsMap()) throw std::runtime_error(where + " must be a mapping");
  for (const auto& kv : n) {
    const std::string key = scalar(kv.first, where + ": a key");
    out[key] = scalar(kv.second, where + "." + key);
  }
  return out;
}

}  // namespace

ProcessSpec load_process_spec(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": not a readable YAML process spec: " + e.what());
  }
  const std::string where = path + ": ";
  if (!root.IsMap()) throw std::runtime_error(where + "a process spec is a mapping");
  for (const auto& kv : root) {
    const std::string k = scalar(kv.first, where + "a key");
    if (k != "process" && k != "components" && k != "qos_overrides")
      throw std::runtime_error(where + "unknown key '" + k + "' (expected process, components, qos_overrides)");
  }
  ProcessSpec spec;
  if (!root["process"] || !root["process"].IsScalar()) throw std::runtime_error(where + "'process' (a name) is missing");
  spec.process = root["process"].as<std::string>();
  const YAML::Node comps = root["components"];
  if (!comps || !comps.IsSequence() || comps.size() == 0)
    throw std::runtime_error(where + "'components' must be a non-empty list");
  for (size_t i = 0; i < comps.size(); ++i) {
    const YAML::Node c = comps[i];
    const std::string at = where + "components[" + std::to_string(i) + "]";
    if (!c.IsMap() || !c["type"] || !c["name"]) throw std::runtime_error(at + " needs 'type' and 'name'");
    for (const auto& kv : c) {
      const std::string k = scalar(kv.first, at + ": a key");
      if (k != "type" && k != "name" && k != "parameters" && k != "remap")
        throw std::runtime_error(at + ": unknown key '" + k + "' (expected type, name, parameters, remap)");
    }
    ComponentSpec cs;
    cs.type = scalar(c["type"], at + ".type");
    cs.name = scalar(c["name"], at + ".name");
    cs.parameters = c["parameters"] && !c["parameters"].IsNull() ? YAML::Clone(c["parameters"])
                                                                 : YAML::Node(YAML::NodeType::Map);
    cs.remap = string_map(c["remap"], at + ".remap");
    spec.components.push_back(std::move(cs));
  }
  spec.qos_overrides = string_map(root["qos_overrides"], where + "qos_overrides");
  return spec;
}

ProcessSpec single_component_spec(const std::string& type, const std::string& name, const std::string& params_file) {
  ProcessSpec spec;
  ComponentSpec c;
  c.type = type;
  c.name = name.empty() ? type.substr(type.rfind(':') + 1) : name;
  c.parameters = YAML::Node(YAML::NodeType::Map);
  if (!params_file.empty()) {
    const std::string path = resolve_data_path(params_file);
    try {
      c.parameters = YAML::LoadFile(path);
    } catch (const YAML::Exception& e) {
      throw std::runtime_error(path + ": not a readable parameter file: " + e.what());
    }
  }
  spec.process = c.name;
  spec.components.push_back(std::move(c));
  return spec;
}

ComponentContext context_from(const ComponentSpec& c, const std::string& process,
                              const std::shared_ptr<dds::Participant>& participant,
                              const std::shared_ptr<dds::QosConfig>& qos) {
  ComponentContext ctx;
  ctx.type = c.type;
  ctx.name = c.name;
  ctx.process = process;
  ctx.participant = participant;
  ctx.qos = qos;
  ctx.parameters = YAML::Clone(c.parameters);
  ctx.remap = c.remap;
  if (const char* e = std::getenv("PALPATE_RESTART_COUNT"); e && *e) {
    char* end = nullptr;
    const long n = std::strtol(e, &end, 10);
    if (*end != '\0' || n < 0) throw std::runtime_error(std::string("PALPATE_RESTART_COUNT: not a count: '") + e + "'");
    ctx.restart_count = static_cast<int>(n);
  }
  if (const char* e = std::getenv("PALPATE_STATE_DIR"); e && *e) ctx.state_dir = e;
  return ctx;
}

}  // namespace palpate
