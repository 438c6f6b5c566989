// The ports and parameters components declare, printed from the declarations that run:
// each component is constructed and configured (never activated) on a participant of its
// own domain, and its PortInfo and ParameterSpec lists are read back. bringup/launch
// --describe builds the graph's topic table from the JSON form.
#pragma once

#include "process_spec.hpp"

#include <nlohmann/json.hpp>

#include <iosfwd>

namespace palpate {

/// Describing joins no running graph: a domain of its own, loopback only.
dds::ParticipantOptions describe_participant_options(dds::ParticipantOptions options);

/// {"process", "components": [{"name", "type", "ports": [...], "parameters": [...]}],
///  "container_ports": [...]}. Throws what a component's configure throws, with its name.
nlohmann::json describe(const ProcessSpec& spec, const std::shared_ptr<dds::QosConfig>& qos,
                        const dds::ParticipantOptions& options);

void print_description(const nlohmann::json& description, bool as_json, std::ostream& out);

}  // namespace palpate
