// palpate::dds — a thin typed layer over two DDS vendors.
//
// A Participant joins one DDS domain through one vendor (Fast DDS or Cyclone DDS, chosen at
// run time). Publisher<T> and Subscription<T> carry the IDL types of palpate/msgs.hpp on
// ROS 2 topic names: "/MTMR/measured_js" is DDS topic "rt/MTMR/measured_js" with type
// "sensor_msgs::msg::dds_::JointState_", XCDR1, keyless — what a ROS 2 node expects.
//
// Failure modes: creating a participant, publisher or subscription throws DdsError with the
// vendor's return code and the topic; publish() returns false (never throws); a sample that
// does not deserialize is dropped and counted in Subscription::status().malformed, one over
// the subscription's byte limit in .oversized.
#pragma once

#include <palpate/dds/qos.hpp>
#include <palpate/dds/type_support.hpp>
#include <palpate/security/keystore.hpp>

#include <atomic>
#include <limits>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Backend { fast_dds, cyclone_dds };
/// "fastdds" | "cyclonedds" (also "fast", "cyclone"); throws DdsError on anything else.
Backend parse_backend(const std::string& name);
const char* to_string(Backend backend);
/// $PALPATE_DDS_BACKEND, else Fast DDS.
Backend backend_from_env();

enum class Transport {
  loopback,  ///< UDP on 127.0.0.1 only, unicast discovery of peers on 127.0.0.1
  network,   ///< the vendor's defaults: all interfaces, multicast discovery
};
Transport parse_transport(const std::string& name);

struct ParticipantOptions {
  int domain_id = 0;  ///< 0..232
  Backend backend = Backend::fast_dds;
  Transport transport = Transport::loopback;
  std::string name = "palpate";
  /// Fast DDS only: also use its shared-memory transport between processes of this host
  /// (segments live in /dev/shm; `fastdds shm clean` removes those of killed processes).
  bool shared_memory = false;
  /// Highest participant index probed on loopback (both vendors use port 7410 + 2·index).
  int max_participants_per_domain = 32;
  /// DDS-Security (docs/security.md): authentication (PKI-DH), access control and AES-GCM
  /// with the files of one enclave; `enclave` empty: unsecured. Participant::create checks
  /// every file first (security::check_enclave) and throws DdsError naming a bad one.
  /// Cyclone DDS secures a domain per process: every Cyclone participant of a process on one
  /// domain has the same enclave.
  std::string enclave;
  security::EnclaveFiles security_files;
};
/// Options from the environment, over `base`: $PALPATE_DDS_BACKEND; the domain from
/// $PALPATE_DOMAIN_ID, else $ROS_DOMAIN_ID; the transport from $PALPATE_TRANSPORT, else loopback
/// if $ROS_LOCALHOST_ONLY=1 or $ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (a ROS 2 shell's
/// settings carry over; palpate's own win). Security as SROS2 sets it: $ROS_SECURITY_ENABLE=true
/// with $ROS_SECURITY_KEYSTORE and $ROS_SECURITY_ENCLAVE_OVERRIDE (else base.enclave) selects
/// KEYSTORE/enclaves/<enclave>; $ROS_SECURITY_STRATEGY=Enforce (the default here) refuses to
/// start without it, Permissive runs unsecured (with a warning) if the enclave is missing;
/// $PALPATE_SECURITY_KEY_PASSWORD opens an encrypted key. Throws DdsError naming a bad variable.
ParticipantOptions options_from_env(ParticipantOptions base = {});

/// "/a/b" → "rt/a/b". Throws DdsError on a name ROS 2 would reject.
std::string dds_topic_name(const std::string& ros_topic);
/// "rt/a/b" → "/a/b"; other names are returned unchanged.
std::string ros_topic_name(const std::string& dds_topic);

/// Nanoseconds on CLOCK_REALTIME, the clock of message stamps and DDS source timestamps.
int64_t now_ns();
/// Nanoseconds on CLOCK_MONOTONIC, for ages and periods.
int64_t steady_ns();

struct SampleInfo {
  int64_t source_timestamp_ns = 0;     ///< writer's clock (CLOCK_REALTIME)
  int64_t reception_steady_ns = 0;     ///< this process's CLOCK_MONOTONIC at delivery
};

/// Counters kept by the vendor listeners; readable from any thread.
struct EndpointStatus {
  int matched = 0;                      ///< currently matched remote endpoints
  uint64_t incompatible_qos = 0;        ///< count of incompatible-QoS events
  std::string last_incompatible_policy; ///< e.g. "RELIABILITY", empty if none
  uint64_t deadline_missed = 0;
  uint64_t malformed = 0;               ///< samples that failed to deserialize (readers)
  uint64_t oversized = 0;               ///< samples over the reader's byte limit, not decoded
  uint64_t refused = 0;                 ///< decoded samples the reader's accept() refused
  uint64_t received = 0;                ///< samples delivered (readers)
};

struct EndpointInfo {
  enum class Kind { writer, reader };
  Kind kind = Kind::writer;
  std::string topic;        ///< ROS name ("/MTMR/measured_js"), or the DDS name if not "rt/"
  std::string dds_topic;    ///< "rt/MTMR/measured_js"
  std::string type_name;    ///< "sensor_msgs::msg::dds_::JointState_"
  std::string guid;         ///< 16 bytes as hex
  std::string vendor;       ///< from the GUID prefix: "eProsima Fast DDS", "Eclipse Cyclone DDS", ...
  bool local = false;       ///< belongs to this participant
  QosProfile qos;           ///< the policies discovery carries (not history depth)
};

namespace detail {

/// This process keeps freed blocks in its heap (palpate::apply_process_settings: 64 MiB mmap
/// and 256 MiB trim thresholds, for the mesh builder), so the megabytes a huge sample took stay
/// resident after they are freed. Whoever frees one calls this: about a second after the last
/// call, a background thread gives the heap's free pages back (malloc_trim).
void release_freed_memory_soon();

/// Where a backend hands a received sample: its serialized bytes (encapsulation header
/// included), on the vendor's delivery thread. The typed layer deserializes them.
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void deliver(const uint8_t* data, size_t length, const SampleInfo& info) = 0;
  /// The longest serialized sample this sink takes (encapsulation included). A backend may
  /// refuse a longer one before reassembling it, and then calls oversized() once for it.
  virtual size_t max_sample_bytes() const { return std::numeric_limits<size_t>::max(); }
  virtual void oversized() {}
};

/// Matching and QoS statuses are read from the vendor on demand (its listeners miss
/// same-process matches in Fast DDS 2.9); deadline misses are counted by listeners.
class WriterImpl {
 public:
  virtual ~WriterImpl() = default;
  virtual bool write(const void* sample) = 0;
  virtual EndpointStatus status() const = 0;
  /// Reliable writers: blocks until every matched reader acknowledged what was written, or
  /// `timeout_s` passed (false). Best effort: true at once.
  virtual bool wait_for_acknowledgments(double timeout_s) = 0;
  std::atomic<uint64_t> deadline_missed{0};
};

class ReaderImpl {
 public:
  virtual ~ReaderImpl() = default;
  virtual EndpointStatus status() const = 0;
  std::atomic<uint64_t> deadline_missed{0};
};

}  // namespace detail

class Participant {
 public:
  /// Joins the domain; throws DdsError if the vendor refuses.
  static std::shared_ptr<Participant> create(const ParticipantOptions& options);
  virtual ~Participant() = default;

  const ParticipantOptions& options() const { return options_; }
  Backend backend() const { return options_.backend; }

  /// All endpoints known through the built-in discovery topics, this participant's included.
  virtual std::vector<EndpointInfo> endpoints() const = 0;

  // Type-erased constructors behind Publisher<T> and Subscription<T>.
  virtual std::unique_ptr<detail::WriterImpl> create_writer(const std::string& ros_topic,
                                                            const TypeSupport& type,
                                                            const QosProfile& qos) = 0;
  /// `sink` must outlive the returned reader.
  virtual std::unique_ptr<detail::ReaderImpl> create_reader(const std::string& ros_topic,
                                                            const TypeSupport& type,
                                                            const QosProfile& qos,
                                                            detail::SampleSink* sink) = 0;

 protected:
  explicit Participant(const ParticipantOptions& options) : options_(options) {}
  /// For an endpoint or topic the vendor refused: with DDS-Security, the likely reason.
  std::string refusal_hint() const {
    return options_.enclave.empty() ? std::string()
                                    : " (DDS-Security: not in the permissions of enclave " + options_.enclave +
                                          "? `palpate security check KEYSTORE " + options_.enclave + "` lists them)";
  }
  ParticipantOptions options_;
};

/// Publishes samples of T on one topic.
template <class T>
class Publisher {
 public:
  Publisher(Participant& participant, const std::string& ros_topic, const QosProfile& qos)
      : topic_(ros_topic),
        impl_(participant.create_writer(ros_topic, type_support<T>(), qos)) {}
  /// Non-blocking for best-effort and for reliable with keep-last history.
  bool publish(const T& sample) { return impl_->write(&sample); }
  EndpointStatus status() const { return impl_->status(); }
  int matched() const { return impl_->status().matched; }
  const std::string& topic() const { return topic_; }

 private:
  std::string topic_;
  std::unique_ptr<detail::WriterImpl> impl_;
};

}  // namespace palpate::dds

#include <palpate/dds/subscription.hpp>
