#include <palpate/bag/bag_metadata.hpp>

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace palpate::bag {
namespace {

// RMW_DURATION_INFINITE as rmw_time_t: {INT64_MAX / 1e9 s, remainder ns}.
constexpr int64_t kInfiniteSec = 9223372036;
constexpr int64_t kInfiniteNsec = 854775807;

void put_duration(std::ostream& out, const char* key, int64_t ns) {
  const int64_t sec = ns < 0 ? kInfiniteSec : ns / 1000000000;
  const int64_t nsec = ns < 0 ? kInfiniteNsec : ns % 1000000000;
  out << "  " << key << ":\n    sec: " << sec << "\n    nsec: " << nsec << "\n";
}

int64_t get_duration(const YAML::Node& n) {
  const auto sec = n["sec"].as<uint64_t>();
  const auto nsec = n["nsec"].as<uint64_t>();
  // Infinite in Humble's form, and the older Fast DDS / Cyclone / Connext forms rosbag2 maps to it.
  if (sec >= 0x7FFFFFFFull || (sec == uint64_t(kInfiniteSec) && nsec == uint64_t(kInfiniteNsec))) return -1;
  return int64_t(sec * 1000000000ull + nsec);
}

int enum_value(const YAML::Node& n, std::initializer_list<std::pair<const char*, int>> names) {
  // Metadata versions ≤ 8 write integers, version 9 names ("reliable", "keep_last", ...).
  try {
    return n.as<int>();
  } catch (const YAML::BadConversion&) {
    const std::string s = n.as<std::string>();
    for (const auto& [name, value] : names)
      if (s == name) return value;
    return 0;
  }
}

std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    if (c == '\n') {
      q += "\\n";
      continue;
    }
    q += c;
  }
  return q + "\"";
}

}  // namespace

std::string offered_qos_profiles_yaml(const std::vector<OfferedQos>& writers) {
  std::ostringstream out;
  for (const OfferedQos& q : writers) {
    out << "- history: " << q.history << "\n  depth: " << q.depth << "\n  reliability: " << q.reliability
        << "\n  durability: " << q.durability << "\n";
    put_duration(out, "deadline", q.deadline_ns);
    put_duration(out, "lifespan", q.lifespan_ns);
    out << "  liveliness: " << q.liveliness << "\n";
    put_duration(out, "liveliness_lease_duration", q.liveliness_lease_ns);
    out << "  avoid_ros_namespace_conventions: false\n";
  }
  std::string s = out.str();
  if (!s.empty()) s.pop_back();  // rosbag2's YAML::Dump has no trailing newline
  return s;
}

std::vector<OfferedQos> parse_offered_qos_profiles(const std::string& yaml) {
  std::vector<OfferedQos> out;
  if (yaml.empty()) return out;
  try {
    const YAML::Node list = YAML::Load(yaml);
    if (!list.IsSequence()) throw std::runtime_error("offered_qos_profiles is not a YAML list");
    for (const auto& n : list) {
      OfferedQos q;
      q.history = enum_value(n["history"], {{"keep_last", 1}, {"keep_all", 2}});
      q.depth = n["depth"].as<int>();
      q.reliability = enum_value(n["reliability"], {{"reliable", 1}, {"best_effort", 2}});
      q.durability = enum_value(n["durability"], {{"transient_local", 1}, {"volatile", 2}});
      q.liveliness = enum_value(n["liveliness"], {{"automatic", 1}, {"manual_by_topic", 3}});
      q.deadline_ns = get_duration(n["deadline"]);
      q.lifespan_ns = get_duration(n["lifespan"]);
      q.liveliness_lease_ns = get_duration(n["liveliness_lease_duration"]);
      out.push_back(q);
    }
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(std::string("offered_qos_profiles: ") + e.what());
  }
  return out;
}

void write_bag_metadata(const std::string& path, const BagMetadata& m) {
  std::ostringstream out;
  out << "rosbag2_bagfile_information:\n  version: " << m.version << "\n  storage_identifier: "
      << m.storage_identifier << "\n  duration:\n    nanoseconds: " << m.duration_ns
      << "\n  starting_time:\n    nanoseconds_since_epoch: " << m.starting_time_ns
      << "\n  message_count: " << m.message_count << "\n  topics_with_message_count:\n";
  for (const BagTopic& t : m.topics)
    out << "    - topic_metadata:\n        name: " << t.name << "\n        type: " << t.type
        << "\n        serialization_format: " << t.serialization_format
        << "\n        offered_qos_profiles: " << quoted(t.offered_qos_profiles)
        << "\n      message_count: " << t.message_count << "\n";
  out << "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n";
  for (const BagFile& f : m.files) out << "    - " << f.path << "\n";
  out << "  files:\n";
  for (const BagFile& f : m.files)
    out << "    - path: " << f.path << "\n      starting_time:\n        nanoseconds_since_epoch: "
        << f.starting_time_ns << "\n      duration:\n        nanoseconds: " << f.duration_ns
        << "\n      message_count: " << f.message_count << "\n";
  std::ofstream file(path);
  file << out.str();
  if (!file.flush()) throw std::runtime_error("cannot write " + path);
}

BagMetadata read_bag_metadata(const std::string& path) {
  BagMetadata m;
  try {
    const YAML::Node root = YAML::LoadFile(path)["rosbag2_bagfile_information"];
    if (!root) throw std::runtime_error("no rosbag2_bagfile_information key");
    m.version = root["version"].as<int>();
    m.storage_identifier = root["storage_identifier"].as<std::string>();
    m.duration_ns = root["duration"]["nanoseconds"].as<uint64_t>();
    m.starting_time_ns = root["starting_time"]["nanoseconds_since_epoch"].as<uint64_t>();
    m.message_count = root["message_count"].as<uint64_t>();
    for (const auto& n : root["topics_with_message_count"]) {
      BagTopic t;
      const auto tm = n["topic_metadata"];
      t.name = tm["name"].as<std::string>();
      t.type = tm["type"].as<std::string>();
      t.serialization_format = tm["serialization_format"].as<std::string>();
      if (tm["offered_qos_profiles"]) t.offered_qos_profiles = tm["offered_qos_profiles"].as<std::string>();
      t.message_count = n["message_count"].as<uint64_t>();
      m.topics.push_back(t);
    }
    if (root["files"]) {
      for (const auto& n : root["files"]) {
        BagFile f;
        f.path = n["path"].as<std::string>();
        f.starting_time_ns = n["starting_time"]["nanoseconds_since_epoch"].as<uint64_t>();
        f.duration_ns = n["duration"]["nanoseconds"].as<uint64_t>();
        f.message_count = n["message_count"].as<uint64_t>();
        m.files.push_back(f);
      }
    } else {
      for (const auto& n : root["relative_file_paths"]) m.files.push_back(BagFile{n.as<std::string>()});
    }
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  return m;
}

}  // namespace palpate::bag
