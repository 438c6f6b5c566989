// What a container process runs: the resolved part of a graph that bringup/launch hands over
// (`--spec FILE`), or one component given on the command line. The graph schema (processes,
// restart policies, paths) is the launcher's alone (bringup/palpate_launch/graph.py); this
// file only reads the launcher's output:
//
//   process: NAME
//   components:
//     - {type: palpate::X, name: x, parameters: {...}, remap: {port: topic}}
//   qos_overrides: {topic: profile}
#pragma once

#include <palpate/framework/component.hpp>

#include <yaml-cpp/yaml.h>

#include <map>
#include <string>
#include <vector>

namespace palpate {

inline constexpr const char* kStatusTopic = "/palpate/status";

struct ComponentSpec {
  std::string type, name;
  YAML::Node parameters;
  std::map<std::string, std::string> remap;
};

struct ProcessSpec {
  std::string process;
  std::vector<ComponentSpec> components;
  std::map<std::string, std::string> qos_overrides;
};

/// Throws std::runtime_error naming the file and the key at fault.
ProcessSpec load_process_spec(const std::string& path);
/// One component alone; `params_file` "" for defaults.
ProcessSpec single_component_spec(const std::string& type, const std::string& name, const std::string& params_file);

ComponentContext context_from(const ComponentSpec& c, const std::string& process,
                              const std::shared_ptr<dds::Participant>& participant,
                              const std::shared_ptr<dds::QosConfig>& qos);

}  // namespace palpate
