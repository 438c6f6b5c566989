// The CDR deserializer of every IDL type (palpate::dds::TypeSupport::deserialize, what both
// DDS backends call on every received sample), and the YAML printer `palpate topic echo` runs
// on what it decoded.
//
// Input: byte 0 picks the type (modulo the number of types in palpate::msgs::all_types(), in
// its order), the rest is the sample as it arrives: encapsulation header + CDR. Byte 0 = 0xFF:
// the type is named instead, by its ROS name and a NUL (`std_msgs/msg/String\0`), the form of
// fuzz/regressions/cdr/, which stays valid when IDL types are added.
// Allowed: deserialize() returns false. Checked where it returns true: the sample serializes
// again, that serialization decodes, and the second decode serializes to the same bytes and
// compares equal (NaN fields aside: there the bytes decide).
#include "fuzz_support.hpp"

#include <palpate/msgs.hpp>

#include <sstream>
#include <vector>

namespace {

using palpate::dds::DynamicSample;
using palpate::dds::TypeSupport;
using palpate::fuzz::finding;

std::vector<uint8_t> encode(const TypeSupport& ts, const void* sample, const char* which) {
  const size_t size = ts.serialized_size(sample);
  std::vector<uint8_t> out(size);
  size_t length = 0;
  if (!ts.serialize(sample, out.data(), out.size(), &length))
    finding(std::string(ts.dds_name) + ": the " + which + " sample does not serialize into serialized_size() = " +
            std::to_string(size) + " bytes");
  if (length > size) finding(std::string(ts.dds_name) + ": serialize() wrote past serialized_size()");
  out.resize(length);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const auto& types = palpate::msgs::all_types();
  const palpate::dds::TypeEntry* found = &types[data[0] % types.size()];
  size_t start = 1;
  if (data[0] == 0xFF) {
    const auto* nul = static_cast<const uint8_t*>(std::memchr(data + 1, 0, size - 1));
    if (!nul) return 0;
    found = palpate::msgs::find_type(std::string(reinterpret_cast<const char*>(data + 1), nul - data - 1));
    if (!found) return 0;
    start = nul - data + 1;
  }
  const palpate::dds::TypeEntry& entry = *found;
  const TypeSupport& ts = *entry.support;
  DynamicSample decoded(ts);
  try {
    if (!ts.deserialize(data + start, size - start, decoded.get())) return 0;
  } catch (...) {
    palpate::fuzz::unexpected_exception(ts.dds_name);
  }
  std::ostringstream yaml;
  entry.print_yaml(yaml, decoded.get());

  const std::vector<uint8_t> first = encode(ts, decoded.get(), "decoded");
  DynamicSample again(ts);
  if (!ts.deserialize(first.data(), first.size(), again.get()))
    finding(std::string(ts.dds_name) + ": a decoded sample's own serialization does not decode");
  const std::vector<uint8_t> second = encode(ts, again.get(), "re-decoded");
  if (first != second) finding(std::string(ts.dds_name) + ": serialize(deserialize(serialize(x))) != serialize(x)");
  if (!ts.equal(decoded.get(), again.get())) {
    // operator== is false for a NaN field that did round-trip; the bytes are equal then.
    std::ostringstream again_yaml;
    entry.print_yaml(again_yaml, again.get());
    if (yaml.str().find("nan") == std::string::npos)
      finding(std::string(ts.dds_name) + ": the round trip changed the sample:\n" + yaml.str() + "\nbecame\n" +
              again_yaml.str());
  }
  return 0;
}
