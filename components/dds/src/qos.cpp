#include <palpate/dds/qos.hpp>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>

namespace palpate::dds {

bool QosProfile::operator==(const QosProfile& o) const {
  return reliability == o.reliability && durability == o.durability && history == o.history &&
         depth == o.depth && deadline_s == o.deadline_s && liveliness == o.liveliness &&
         lease_s == o.lease_s && lifespan_s == o.lifespan_s &&
         synchronous_publish == o.synchronous_publish;
}

QosProfile ros2_sensor_data() {
  QosProfile p;
  p.name = "sensor_data";
  p.reliability = Reliability::best_effort;
  p.durability = Durability::volatile_;
  p.history = History::keep_last;
  p.depth = 5;
  return p;
}

QosProfile ros2_default() {
  QosProfile p;
  p.name = "default";
  p.reliability = Reliability::reliable;
  p.durability = Durability::volatile_;
  p.history = History::keep_last;
  p.depth = 10;
  return p;
}

const char* to_string(Reliability r) {
  return r == Reliability::reliable ? "reliable" : "best_effort";
}
const char* to_string(Durability d) {
  return d == Durability::transient_local ? "transient_local" : "volatile";
}
const char* to_string(History h) { return h == History::keep_all ? "keep_all" : "keep_last"; }
const char* to_string(Liveliness l) {
  return l == Liveliness::manual_by_topic ? "manual_by_topic" : "automatic";
}

namespace {

[[noreturn]] void fail(const std::string& origin, const std::string& where, const std::string& what) {
  throw QosError(origin + ": " + where + ": " + what);
}

/// A key, a profile name or a topic, which must be a string: a list, a mapping or null there
/// is named, not left to yaml-cpp's conversion error.
std::string scalar(const YAML::Node& node, const std::string& origin, const std::string& where) {
  if (!node.IsScalar()) fail(origin, where, "expected a string");
  return node.Scalar();
}

template <class E>
E parse_enum(const YAML::Node& node, const std::string& origin, const std::string& where,
             std::initializer_list<std::pair<const char*, E>> choices) {
  std::string value;
  try {
    value = node.as<std::string>();
  } catch (const YAML::Exception&) {
    fail(origin, where, "expected a string");
  }
  std::string names;
  for (const auto& [name, e] : choices) {
    if (value == name) return e;
    names += names.empty() ? name : std::string(", ") + name;
  }
  fail(origin, where, "'" + value + "' is not one of: " + names);
}

double parse_ms(const YAML::Node& node, const std::string& origin, const std::string& where) {
  double ms = 0;
  try {
    ms = node.as<double>();
  } catch (const YAML::Exception&) {
    fail(origin, where, "expected a number of milliseconds");
  }
  if (!std::isfinite(ms) || ms < 0) fail(origin, where, "must be a finite number >= 0 (ms)");
  return ms * 1e-3;
}

QosProfile parse_profile(const std::string& name, const YAML::Node& node, const std::string& origin,
                         QosProfile p) {
  const std::string where = "profile '" + name + "'";
  if (!node.IsMap()) fail(origin, where, "expected a mapping of QoS policies");
  static const std::set<std::string> keys = {"reliability", "durability", "history", "depth",
                                             "deadline_ms", "liveliness", "lease_ms",
                                             "lifespan_ms", "publish_mode", "base"};
  p.name = name;
  for (const auto& kv : node) {
    const std::string key = scalar(kv.first, origin, where + ": a key");
    if (!keys.count(key)) {
      std::string all;
      for (const auto& k : keys) all += (all.empty() ? "" : ", ") + k;
      fail(origin, where, "unknown key '" + key + "' (expected one of: " + all + ")");
    }
  }
  if (node["reliability"])
    p.reliability = parse_enum<Reliability>(node["reliability"], origin, where + ".reliability",
                                            {{"reliable", Reliability::reliable},
                                             {"best_effort", Reliability::best_effort}});
  if (node["durability"])
    p.durability = parse_enum<Durability>(node["durability"], origin, where + ".durability",
                                          {{"volatile", Durability::volatile_},
                                           {"transient_local", Durability::transient_local}});
  if (node["history"])
    p.history = parse_enum<History>(node["history"], origin, where + ".history",
                                     {{"keep_last", History::keep_last},
                                      {"keep_all", History::keep_all}});
  if (node["depth"]) {
    int depth = 0;
    try {
      depth = node["depth"].as<int>();
    } catch (const YAML::Exception&) {
      fail(origin, where + ".depth", "expected an integer");
    }
    if (depth < 1 || depth > 100000) fail(origin, where + ".depth", "must be in [1, 100000]");
    p.depth = depth;
  }
  if (node["deadline_ms"]) p.deadline_s = parse_ms(node["deadline_ms"], origin, where + ".deadline_ms");
  if (node["liveliness"])
    p.liveliness = parse_enum<Liveliness>(node["liveliness"], origin, where + ".liveliness",
                                          {{"automatic", Liveliness::automatic},
                                           {"manual_by_topic", Liveliness::manual_by_topic}});
  if (node["lease_ms"]) p.lease_s = parse_ms(node["lease_ms"], origin, where + ".lease_ms");
  if (node["lifespan_ms"]) p.lifespan_s = parse_ms(node["lifespan_ms"], origin, where + ".lifespan_ms");
  if (node["publish_mode"])
    p.synchronous_publish = parse_enum<bool>(node["publish_mode"], origin, where + ".publish_mode",
                                             {{"synchronous", true}, {"asynchronous", false}});
  return p;
}

}  // namespace

QosConfig::QosConfig() {
  profiles_["default"] = ros2_default();
  profiles_["sensor_data"] = ros2_sensor_data();
}

QosConfig QosConfig::load_file(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw QosError(path + ": cannot read the QoS file");
  } catch (const YAML::Exception& e) {
    throw QosError(path + ": invalid YAML: " + e.what());
  }
  std::stringstream ss;
  ss << root;
  return load_string(ss.str(), path);
}

QosConfig QosConfig::load_string(const std::string& yaml, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw QosError(origin + ": invalid YAML: " + e.what());
  }
  QosConfig config;
  config.origin_ = origin;
  if (!root.IsMap()) throw QosError(origin + ": expected a mapping with 'profiles' and 'topics'");
  for (const auto& kv : root) {
    const std::string key = scalar(kv.first, origin, "top level: a key");
    if (key != "profiles" && key != "topics" && key != "default_profile" && key != "transport")
      fail(origin, "top level",
           "unknown key '" + key + "' (expected profiles, topics, default_profile, transport)");
  }
  const YAML::Node profiles = root["profiles"];
  if (!profiles || !profiles.IsMap()) fail(origin, "profiles", "missing or not a mapping");
  // Profiles may name a `base` profile to start from; resolve in file order.
  for (const auto& kv : profiles) {
    const std::string name = scalar(kv.first, origin, "profiles: a profile name");
    QosProfile start;
    if (kv.second.IsMap() && kv.second["base"]) {
      const std::string base = scalar(kv.second["base"], origin, "profile '" + name + "'.base");
      if (!config.has_profile(base))
        fail(origin, "profile '" + name + "'.base", "unknown profile '" + base + "' (define it earlier)");
      start = config.profile(base);
    }
    const QosProfile p = parse_profile(name, kv.second, origin, start);
    config.profiles_[name] = p;
  }
  if (const YAML::Node t = root["transport"]) {
    if (!t.IsMap()) fail(origin, "transport", "expected a mapping {kind, shared_memory}");
    for (const auto& kv : t) {
      const std::string key = scalar(kv.first, origin, "transport: a key");
      if (key != "kind" && key != "shared_memory")
        fail(origin, "transport", "unknown key '" + key + "' (expected kind, shared_memory)");
    }
    if (t["kind"])
      config.transport_kind_ = parse_enum<std::string>(t["kind"], origin, "transport.kind",
                                                       {{"loopback", "loopback"}, {"network", "network"}});
    if (t["shared_memory"]) {
      try {
        config.shared_memory_ = t["shared_memory"].as<bool>();
      } catch (const YAML::Exception&) {
        fail(origin, "transport.shared_memory", "expected true or false");
      }
    }
  }
  if (root["default_profile"]) {
    const std::string d = scalar(root["default_profile"], origin, "default_profile");
    if (!config.has_profile(d)) fail(origin, "default_profile", "unknown profile '" + d + "'");
    config.default_profile_ = d;
  }
  if (const YAML::Node topics = root["topics"]) {
    if (!topics.IsMap()) fail(origin, "topics", "expected a mapping of topic: profile");
    for (const auto& kv : topics) {
      const std::string topic = scalar(kv.first, origin, "topics: a topic");
      const std::string prof = scalar(kv.second, origin, "topics." + topic);
      if (!config.has_profile(prof))
        fail(origin, "topics." + topic, "unknown profile '" + prof + "'");
      config.topics_[topic] = prof;
    }
  }
  return config;
}

bool QosConfig::has_profile(const std::string& name) const { return profiles_.count(name) > 0; }

const QosProfile& QosConfig::profile(const std::string& name) const {
  auto it = profiles_.find(name);
  if (it == profiles_.end()) {
    std::string all;
    for (const auto& kv : profiles_) all += (all.empty() ? "" : ", ") + kv.first;
    throw QosError(origin_ + ": unknown QoS profile '" + name + "' (known: " + all + ")");
  }
  return it->second;
}

const QosProfile& QosConfig::for_topic(const std::string& topic, const std::string& port_profile) const {
  auto it = topics_.find(topic);
  if (it != topics_.end()) return profile(it->second);
  if (!port_profile.empty()) return profile(port_profile);
  return profile(default_profile_);
}

void QosConfig::assign(const std::string& topic, const std::string& profile_name) {
  profile(profile_name);  // throws if unknown
  topics_[topic] = profile_name;
}

std::vector<std::string> QosConfig::profile_names() const {
  std::vector<std::string> names;
  for (const auto& kv : profiles_) names.push_back(kv.first);
  return names;
}

const char* qos_policy_name(int id) {
  // Policy ids of the DDS specification (DDS 1.4, 2.2.3), as both vendors report them.
  switch (id) {
    case 1: return "USER_DATA";
    case 2: return "DURABILITY";
    case 3: return "PRESENTATION";
    case 4: return "DEADLINE";
    case 5: return "LATENCY_BUDGET";
    case 6: return "OWNERSHIP";
    case 7: return "OWNERSHIP_STRENGTH";
    case 8: return "LIVELINESS";
    case 9: return "TIME_BASED_FILTER";
    case 10: return "PARTITION";
    case 11: return "RELIABILITY";
    case 12: return "DESTINATION_ORDER";
    case 13: return "HISTORY";
    case 14: return "RESOURCE_LIMITS";
    case 15: return "ENTITY_FACTORY";
    case 16: return "WRITER_DATA_LIFECYCLE";
    case 17: return "READER_DATA_LIFECYCLE";
    case 18: return "TOPIC_DATA";
    case 19: return "GROUP_DATA";
    case 20: return "TRANSPORT_PRIORITY";
    case 21: return "LIFESPAN";
    case 22: return "DURABILITY_SERVICE";
    case 23: return "DATA_REPRESENTATION";
    case 24: return "TYPE_CONSISTENCY_ENFORCEMENT";
    default: return "UNKNOWN_POLICY";
  }
}

}  // namespace palpate::dds
