// rosbag2's side files, so `ros2 bag info/play` accept a palpate recording as their own:
//  - metadata.yaml beside the .mcap files (rosbag2_bagfile_information, version 5 = Humble's;
//    later distros read version 5 too);
//  - the offered_qos_profiles string (a YAML list, one entry per writer) that rosbag2 keeps
//    in each Channel's metadata and in metadata.yaml, with rmw's enum values as integers
//    (the form of metadata versions ≤ 8, which every distro decodes).
//
// Failure modes: write_bag_metadata throws std::runtime_error naming the path if it cannot
// write; read_bag_metadata throws std::runtime_error naming the path and the missing key.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace palpate::bag {

/// One writer's offered QoS in rmw's terms (rmw/types.h enum values).
struct OfferedQos {
  enum History { history_system_default = 0, keep_last = 1, keep_all = 2, history_unknown = 3 };
  enum Reliability { reliability_system_default = 0, reliable = 1, best_effort = 2 };
  enum Durability { durability_system_default = 0, transient_local = 1, volatile_ = 2 };
  enum Liveliness { liveliness_system_default = 0, automatic = 1, manual_by_topic = 3 };
  /// Discovery does not carry history: rosbag2 records "unknown" (3) with depth 0 as well.
  int history = history_unknown;
  int depth = 0;
  int reliability = reliable;
  int durability = volatile_;
  int liveliness = automatic;
  int64_t deadline_ns = -1;  ///< -1: infinite
  int64_t lifespan_ns = -1;
  int64_t liveliness_lease_ns = -1;
};

std::string offered_qos_profiles_yaml(const std::vector<OfferedQos>& writers);
/// Parses what offered_qos_profiles_yaml (or rosbag2, any metadata version) writes; an empty
/// string gives an empty list. Throws std::runtime_error on text that is not such a list.
std::vector<OfferedQos> parse_offered_qos_profiles(const std::string& yaml);

struct BagTopic {
  std::string name, type, serialization_format = "cdr", offered_qos_profiles;
  uint64_t message_count = 0;
};

struct BagFile {
  std::string path;  ///< relative to the bag directory
  uint64_t starting_time_ns = 0, duration_ns = 0, message_count = 0;
};

struct BagMetadata {
  int version = 5;
  std::string storage_identifier = "mcap";
  uint64_t starting_time_ns = 0, duration_ns = 0, message_count = 0;
  std::vector<BagTopic> topics;
  std::vector<BagFile> files;
};

void write_bag_metadata(const std::string& path, const BagMetadata& metadata);
BagMetadata read_bag_metadata(const std::string& path);

}  // namespace palpate::bag
