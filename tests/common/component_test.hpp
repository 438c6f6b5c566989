// What the component tests over loopback DDS share: a participant on the test's own domain,
// the repository's QoS file, and a component context built from YAML parameters with its
// ports remapped (so tests never cross topics).
#pragma once

#include <palpate/base/data_path.hpp>
#include <palpate/framework/component.hpp>

#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <thread>

namespace palpate::test {

/// One participant per test binary: the first call fixes the domain.
inline std::shared_ptr<dds::Participant> participant(int domain_id) {
  static auto p = [domain_id] {
    dds::ParticipantOptions o;
    o.domain_id = domain_id;
    return dds::Participant::create(o);
  }();
  return p;
}

inline std::shared_ptr<dds::QosConfig> repo_qos() {
  return std::make_shared<dds::QosConfig>(dds::QosConfig::load_file(palpate::data_dir() + "/config/qos.yaml"));
}

inline ComponentContext context(std::shared_ptr<dds::Participant> p, const std::string& type, const std::string& params,
                                const std::map<std::string, std::string>& remap) {
  ComponentContext c;
  c.type = type;
  c.name = type.substr(type.rfind(':') + 1);
  c.participant = std::move(p);
  c.qos = repo_qos();
  c.parameters = YAML::Load(params);
  c.remap = remap;
  return c;
}

/// The context, created, configured and activated.
inline std::unique_ptr<Component> start(const ComponentContext& c) {
  auto comp = create_component(c);
  comp->configure();
  comp->activate();
  return comp;
}

/// A status value of the component's figures by key; "(no KEY)" if it is not reported.
inline std::string value(const ComponentFigures& f, const std::string& key) {
  for (const auto& [k, v] : f.values)
    if (k == key) return v;
  return "(no " + key + ")";
}

/// Polls `pred` every 5 ms until it holds or `timeout_s` passes; returns its last value.
template <class Pred>
bool wait_until(Pred pred, double timeout_s = 5.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

}  // namespace palpate::test
