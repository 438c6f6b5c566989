#include <palpate/dds/participant.hpp>

#include "backends.hpp"

#include <malloc.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <thread>

namespace palpate::dds {

namespace detail {

namespace {
// One per process, never destroyed (a request may come from a vendor thread while the process
// exits): the thread waits for a second without requests, then trims.
struct Trimmer {
  std::mutex mutex;
  std::condition_variable cv;
  int64_t last_request_ns = 0;
  bool pending = false;
  std::thread thread;
  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      cv.wait(lock, [this] { return pending; });
      const int64_t due = last_request_ns + 1'000'000'000;
      const int64_t now = steady_ns();
      if (now < due) {
        cv.wait_for(lock, std::chrono::nanoseconds(due - now));
        continue;
      }
      pending = false;
      lock.unlock();
      malloc_trim(0);
      lock.lock();
    }
  }
};
}  // namespace

void release_freed_memory_soon() {
  static Trimmer* trimmer = [] {
    auto* t = new Trimmer;
    t->thread = std::thread([t] { t->run(); });
    t->thread.detach();
    return t;
  }();
  {
    std::lock_guard<std::mutex> lock(trimmer->mutex);
    trimmer->last_request_ns = steady_ns();
    trimmer->pending = true;
  }
  trimmer->cv.notify_one();
}

std::string security_user_data() { return std::string(kSecurityProperty) + "=" + kAuthClassId + ";"; }

std::string auth_from_user_data(const std::string& user_data) {
  const std::string key = std::string(kSecurityProperty) + "=";
  for (size_t at = 0; at < user_data.size();) {  // each "key=value;" in turn
    const size_t end = std::min(user_data.find(';', at), user_data.size());
    if (user_data.compare(at, key.size(), key) == 0 && end - at > key.size())
      return user_data.substr(at + key.size(), end - at - key.size());
    at = end + 1;
  }
  return "";
}

std::string unsecured_peer_warning(const std::string& peer_name, int domain_id, const std::string& auth) {
  return "palpate: warning: participant '" + peer_name + "' on domain " + std::to_string(domain_id) +
         " requires DDS-Security authentication (" + auth +
         "); this participant is unsecured, so the secured graph refuses it and it will receive nothing from it: "
         "run with ROS_SECURITY_ENABLE=true, ROS_SECURITY_KEYSTORE and an enclave (docs/security.md)";
}

}  // namespace detail

Backend parse_backend(const std::string& name) {
  if (name == "fastdds" || name == "fast" || name == "fastrtps") return Backend::fast_dds;
  if (name == "cyclonedds" || name == "cyclone") return Backend::cyclone_dds;
  throw DdsError("unknown DDS backend '" + name + "' (expected fastdds or cyclonedds)");
}

const char* to_string(Backend backend) {
  return backend == Backend::fast_dds ? "fastdds" : "cyclonedds";
}

Backend backend_from_env() {
  const char* env = std::getenv("PALPATE_DDS_BACKEND");
  return (env && *env) ? parse_backend(env) : Backend::fast_dds;
}

Transport parse_transport(const std::string& name) {
  if (name == "loopback") return Transport::loopback;
  if (name == "network") return Transport::network;
  throw DdsError("unknown transport '" + name + "' (expected loopback or network)");
}

namespace {
const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}
}  // namespace

namespace {
/// ROS 2's security variables (SROS2), read the way rcl reads them.
ParticipantOptions security_from_env(ParticipantOptions o) {
  const char* enable = env("ROS_SECURITY_ENABLE");
  if (enable && std::string(enable) != "true" && std::string(enable) != "false")
    std::cerr << "palpate: warning: ROS_SECURITY_ENABLE='" << enable
              << "' is not 'true': running unsecured (as ROS 2 does)\n";
  if (!enable || std::string(enable) != "true") return o;
  const std::string strategy = env("ROS_SECURITY_STRATEGY") ? env("ROS_SECURITY_STRATEGY") : "Enforce";
  if (strategy != "Enforce" && strategy != "Permissive")
    throw DdsError("ROS_SECURITY_STRATEGY='" + strategy + "': expected Enforce or Permissive");
  const bool enforce = strategy == "Enforce";
  const char* keystore = env("ROS_SECURITY_KEYSTORE");
  if (const char* e = env("ROS_SECURITY_ENCLAVE_OVERRIDE")) o.enclave = e;
  std::string missing;
  if (!keystore) missing = "ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is not set";
  else if (o.enclave.empty()) missing = "ROS_SECURITY_ENABLE=true but no enclave (ROS_SECURITY_ENCLAVE_OVERRIDE) is set";
  std::string dir;
  if (missing.empty()) {
    try {
      dir = security::enclave_dir(std::filesystem::absolute(keystore).lexically_normal().string(), o.enclave);
    } catch (const security::SecurityError& e) {
      throw DdsError(std::string("ROS_SECURITY_ENCLAVE_OVERRIDE: ") + e.what());
    }
    if (!std::filesystem::is_directory(dir)) missing = "enclave " + o.enclave + ": no directory " + dir;
  }
  if (!missing.empty()) {
    if (enforce) throw DdsError("DDS-Security (ROS_SECURITY_STRATEGY=Enforce): " + missing);
    std::cerr << "palpate: warning: " << missing << "; running UNSECURED (ROS_SECURITY_STRATEGY=Permissive)\n";
    o.enclave.clear();
    return o;
  }
  o.security_files = security::enclave_files(dir);
  if (const char* pw = env("PALPATE_SECURITY_KEY_PASSWORD")) o.security_files.key_password = pw;
  return o;
}
}  // namespace

ParticipantOptions options_from_env(ParticipantOptions o) {
  if (const char* b = env("PALPATE_DDS_BACKEND")) o.backend = parse_backend(b);
  // A ROS 2 user's shell settings carry over; palpate's own variables win.
  const char* domain_var = env("PALPATE_DOMAIN_ID") ? "PALPATE_DOMAIN_ID" : "ROS_DOMAIN_ID";
  if (const char* d = env(domain_var)) {
    char* end = nullptr;
    const long v = std::strtol(d, &end, 10);
    if (*end != '\0' || v < 0 || v > 232)
      throw DdsError(std::string(domain_var) + "='" + d + "' is not a domain id in [0, 232]");
    o.domain_id = static_cast<int>(v);
  }
  if (const char* t = env("PALPATE_TRANSPORT")) {
    o.transport = parse_transport(t);
  } else {
    const char* only = env("ROS_LOCALHOST_ONLY");
    const char* range = env("ROS_AUTOMATIC_DISCOVERY_RANGE");
    if ((only && std::string(only) == "1") || (range && std::string(range) == "LOCALHOST"))
      o.transport = Transport::loopback;
  }
  return security_from_env(o);
}

std::string dds_topic_name(const std::string& ros_topic) {
  if (ros_topic.empty() || ros_topic == "/") throw DdsError("empty topic name");
  std::string name = ros_topic[0] == '/' ? ros_topic.substr(1) : ros_topic;
  bool prev_slash = true;
  for (char c : name) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/';
    if (!ok) throw DdsError("topic '" + ros_topic + "': character '" + std::string(1, c) +
                            "' is not allowed (ROS 2 names use [A-Za-z0-9_/])");
    if (c == '/' && prev_slash) throw DdsError("topic '" + ros_topic + "': empty name segment");
    if (prev_slash && std::isdigit(static_cast<unsigned char>(c)))
      throw DdsError("topic '" + ros_topic + "': a name segment may not start with a digit");
    prev_slash = c == '/';
  }
  if (prev_slash) throw DdsError("topic '" + ros_topic + "': trailing '/'");
  return "rt/" + name;
}

std::string ros_topic_name(const std::string& dds_topic) {
  if (dds_topic.rfind("rt/", 0) == 0) return "/" + dds_topic.substr(3);
  return dds_topic;
}

int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

int64_t steady_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::shared_ptr<Participant> Participant::create(const ParticipantOptions& options) {
  if (options.domain_id < 0 || options.domain_id > 232)
    throw DdsError("domain id " + std::to_string(options.domain_id) + " is outside [0, 232]");
  if (!options.enclave.empty()) {
    if (options.domain_id > 230)
      throw DdsError("DDS-Security, enclave " + options.enclave + ": domain " + std::to_string(options.domain_id) +
                     " is outside the governance's domains 0..230 (the most Cyclone DDS parses)");
    // Every file is read and checked before a vendor sees it: the vendors' own messages name
    // neither the file nor the reason, and a participant that starts must start secured.
    try {
      security::check_enclave(options.security_files, static_cast<int64_t>(std::time(nullptr)));
    } catch (const security::SecurityError& e) {
      throw DdsError("DDS-Security, enclave " + options.enclave + ": " + e.what());
    }
  }
  switch (options.backend) {
    case Backend::fast_dds: return detail::make_fastdds_participant(options);
    case Backend::cyclone_dds: return detail::make_cyclone_participant(options);
  }
  throw DdsError("unknown backend");
}

std::string detail::vendor_name(uint8_t b0, uint8_t b1) {
  // RTPS vendor ids (OMG's list); both vendors put theirs in the first GUID-prefix bytes.
  if (b0 == 0x01) {
    switch (b1) {
      case 0x01: return "RTI Connext DDS";
      case 0x0f: return "eProsima Fast DDS";
      case 0x10: return "Eclipse Cyclone DDS";
      case 0x12: return "RustDDS";
      default: break;
    }
  }
  char buf[32];
  snprintf(buf, sizeof buf, "vendor %02x.%02x", b0, b1);
  return buf;
}

std::string detail::guid_hex(const uint8_t* bytes16) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (int i = 0; i < 16; ++i) {
    if (i == 12) s += '.';
    s += digits[bytes16[i] >> 4];
    s += digits[bytes16[i] & 15];
  }
  return s;
}

}  // namespace palpate::dds
