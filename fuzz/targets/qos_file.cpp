// QoS files: dds::QosConfig::load_file, what every process reads at start-up (the graph's
// qos_file) — the YAML parse, the profiles and their `base`, the policies, `transport`,
// `default_profile` and the topic map; then every lookup a participant makes.
//
// Input: the QoS file.
// Allowed: dds::QosError (its header: every problem is a QosError naming the file and the key).
#include "fuzz_support.hpp"

#include <palpate/dds/qos.hpp>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = palpate::fuzz::write_scratch("qos.yaml", data, size);
  try {
    const palpate::dds::QosConfig config = palpate::dds::QosConfig::load_file(path);
    for (const std::string& name : config.profile_names()) {
      const palpate::dds::QosProfile& p = config.profile(name);
      if (p.depth < 1 || p.depth > 100000 || !(p.deadline_s >= 0) || !(p.lease_s >= 0) || !(p.lifespan_s >= 0))
        palpate::fuzz::finding("profile '" + name + "' was accepted out of range");
    }
    config.for_topic("/MTMR/measured_js");
    config.for_topic("/palpate/scene_mesh", "scene");
  } catch (const palpate::dds::QosError&) {
    return 0;
  } catch (...) {
    palpate::fuzz::unexpected_exception("dds::QosConfig::load_file");
  }
  return 0;
}
