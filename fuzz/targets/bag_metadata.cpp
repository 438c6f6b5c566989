// rosbag2's metadata.yaml beside a recording, as `palpate bag info/play` read it:
// bag::read_bag_metadata, and parse_offered_qos_profiles on each topic's offered_qos_profiles
// (a YAML document inside a YAML string).
//
// Input: the metadata.yaml.
// Allowed: std::runtime_error (its header: "throws std::runtime_error naming the path and the
// missing key"; offered_qos_profiles: "Throws std::runtime_error on text that is not such a list").
#include "fuzz_support.hpp"

#include <palpate/bag/bag_metadata.hpp>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = palpate::fuzz::write_scratch("metadata.yaml", data, size);
  try {
    const palpate::bag::BagMetadata m = palpate::bag::read_bag_metadata(path);
    for (const auto& t : m.topics) {
      try {
        palpate::bag::parse_offered_qos_profiles(t.offered_qos_profiles);
      } catch (const std::runtime_error&) {
      }
    }
  } catch (const std::runtime_error&) {
    return 0;
  } catch (...) {
    palpate::fuzz::unexpected_exception("bag::read_bag_metadata");
  }
  return 0;
}
