// QoS profiles as data: named profiles in a YAML file, assigned per topic.
//
// File format (config/qos.yaml):
//   profiles:
//     loop: {reliability: best_effort, durability: volatile, history: keep_last, depth: 1,
//            deadline_ms: 5, liveliness: automatic, lease_ms: 1000, lifespan_ms: 0}
//   topics:
//     /MTMR/measured_js: loop
//   default_profile: default
//   transport: {kind: loopback, shared_memory: false}   # participant transport choices
// Times are milliseconds (0 or absent: infinite). Every key is checked; a misspelt key,
// an unknown profile or an out-of-range value is a QosError naming the file and the key.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate::dds {

class QosError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Reliability { best_effort, reliable };
enum class Durability { volatile_, transient_local };
enum class History { keep_last, keep_all };
enum class Liveliness { automatic, manual_by_topic };

struct QosProfile {
  std::string name = "default";
  Reliability reliability = Reliability::reliable;
  Durability durability = Durability::volatile_;
  History history = History::keep_last;
  int depth = 10;
  double deadline_s = 0;       ///< 0: infinite
  Liveliness liveliness = Liveliness::automatic;
  double lease_s = 0;          ///< liveliness lease, 0: infinite
  double lifespan_s = 0;       ///< 0: infinite
  /// Fast DDS only: publish from the writing thread (true) or from a background thread.
  bool synchronous_publish = true;

  bool operator==(const QosProfile& o) const;
};

/// ROS 2's rmw_qos_profile_sensor_data and rmw_qos_profile_default.
QosProfile ros2_sensor_data();
QosProfile ros2_default();

const char* to_string(Reliability);
const char* to_string(Durability);
const char* to_string(History);
const char* to_string(Liveliness);

/// A parsed QoS file: named profiles plus the topic → profile map.
class QosConfig {
 public:
  /// Built-in profiles only (ROS 2's `default` and `sensor_data`), no topic map.
  QosConfig();
  static QosConfig load_file(const std::string& path);
  static QosConfig load_string(const std::string& yaml, const std::string& origin = "<string>");

  /// Throws QosError naming the profile if it does not exist.
  const QosProfile& profile(const std::string& name) const;
  bool has_profile(const std::string& name) const;
  /// The profile mapped to `topic`, else the port's own choice `port_profile` if not
  /// empty, else the file's default profile.
  const QosProfile& for_topic(const std::string& topic, const std::string& port_profile = {}) const;
  /// Map a topic to a profile (launch-file overrides); throws on an unknown profile.
  void assign(const std::string& topic, const std::string& profile_name);
  std::vector<std::string> profile_names() const;
  const std::string& origin() const { return origin_; }
  /// The file's `transport:` section: "loopback" or "network", and Fast DDS shared memory.
  const std::string& transport_kind() const { return transport_kind_; }
  bool shared_memory() const { return shared_memory_; }

 private:
  std::map<std::string, QosProfile> profiles_;
  std::map<std::string, std::string> topics_;
  std::string default_profile_ = "default";
  std::string origin_ = "<built-in>";
  std::string transport_kind_ = "loopback";
  bool shared_memory_ = false;
};

/// Standard DDS QoS policy name for a policy id (as in the incompatible-QoS statuses).
const char* qos_policy_name(int policy_id);

}  // namespace palpate::dds
