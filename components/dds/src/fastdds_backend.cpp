// Fast DDS backend: forwards to eProsima's DDS API. The only type code is GenericDataType,
// which adapts a palpate TypeSupport to Fast DDS's TopicDataType.
#include "backends.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <palpate/dds/fastdds_qos.hpp>

#include <cmath>
#include <map>
#include <set>
#include <mutex>
#include <vector>

namespace palpate::dds::detail {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps;

/// What the reader side hands Fast DDS to "deserialize" into: the raw payload. palpate's
/// typed layer decodes it, so a malformed sample is counted, not lost in a vendor log.
struct RawSample {
  std::vector<uint8_t> bytes;
};

class GenericDataType : public fdds::TopicDataType {
 public:
  explicit GenericDataType(const TypeSupport& ts) : ts_(ts) {
    setName(ts.dds_name);
    m_typeSize = static_cast<uint32_t>(std::min<size_t>(ts.max_serialized_size_hint, 1u << 20));
    m_isGetKeyDefined = false;
  }
  // Writers pass a T; readers receive into a RawSample (see createData).
  bool serialize(void* data, frtps::rtps::SerializedPayload_t* payload) override {
    size_t length = 0;
    if (!ts_.serialize(data, payload->data, payload->max_size, &length)) return false;
    payload->length = static_cast<uint32_t>(length);
    payload->encapsulation = CDR_LE;
    return true;
  }
  bool deserialize(frtps::rtps::SerializedPayload_t* payload, void* data) override {
    auto* raw = static_cast<RawSample*>(data);
    raw->bytes.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    const TypeSupport* ts = &ts_;
    return [ts, data]() { return static_cast<uint32_t>(ts->serialized_size(data)); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, frtps::rtps::InstanceHandle_t*, bool) override { return false; }

 private:
  const TypeSupport& ts_;
};

frtps::Duration_t to_duration(double seconds) {
  if (seconds <= 0 || !std::isfinite(seconds)) return frtps::c_TimeInfinite;
  const double whole = std::floor(seconds);
  return frtps::Duration_t(static_cast<int32_t>(whole),
                           static_cast<uint32_t>((seconds - whole) * 1e9));
}

double from_duration(const frtps::Duration_t& d) {
  if (d == frtps::c_TimeInfinite) return 0;
  return d.seconds + d.nanosec * 1e-9;
}

template <class Q>
void apply_common(const QosProfile& p, Q& q) {
  q.reliability().kind = p.reliability == Reliability::reliable ? fdds::RELIABLE_RELIABILITY_QOS
                                                                : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = p.durability == Durability::transient_local
                            ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                            : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = p.history == History::keep_all ? fdds::KEEP_ALL_HISTORY_QOS
                                                    : fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = p.depth;
  q.deadline().period = to_duration(p.deadline_s);
  q.liveliness().kind = p.liveliness == Liveliness::manual_by_topic
                            ? fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS
                            : fdds::AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = to_duration(p.lease_s);
  if (p.lease_s > 0) q.liveliness().announcement_period = to_duration(p.lease_s / 3);
  q.endpoint().history_memory_policy =
      frtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  q.data_sharing().off();
}

template <class Q>
QosProfile profile_from(const Q& q) {
  QosProfile p;
  p.name = "discovered";
  p.reliability = q.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS ? Reliability::reliable
                                                                          : Reliability::best_effort;
  p.durability = q.m_durability.kind == fdds::VOLATILE_DURABILITY_QOS ? Durability::volatile_
                                                                       : Durability::transient_local;
  p.deadline_s = from_duration(q.m_deadline.period);
  p.liveliness = q.m_liveliness.kind == fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS
                     ? Liveliness::manual_by_topic
                     : Liveliness::automatic;
  p.lease_s = from_duration(q.m_liveliness.lease_duration);
  p.depth = 0;
  return p;
}

std::string guid_string(const frtps::rtps::GUID_t& g) {
  uint8_t b[16];
  for (int i = 0; i < 12; ++i) b[i] = g.guidPrefix.value[i];
  for (int i = 0; i < 4; ++i) b[12 + i] = g.entityId.value[i];
  return guid_hex(b);
}

class FastWriter : public WriterImpl, public fdds::DataWriterListener {
 public:
  bool write(const void* sample) override {
    // DataWriter::write(void*) returns bool in Fast DDS 2.9.
    return writer->write(const_cast<void*>(sample));
  }
  EndpointStatus status() const override {
    EndpointStatus st;
    fdds::PublicationMatchedStatus m;
    if (writer->get_publication_matched_status(m) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      st.matched = m.current_count;
    fdds::OfferedIncompatibleQosStatus q;
    if (writer->get_offered_incompatible_qos_status(q) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK &&
        q.total_count > 0) {
      st.incompatible_qos = q.total_count;
      st.last_incompatible_policy = qos_policy_name(static_cast<int>(q.last_policy_id));
    }
    st.deadline_missed = deadline_missed.load();
    return st;
  }
  void on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus&) override {
    deadline_missed.fetch_add(1);
  }
  fdds::DataWriter* writer = nullptr;
  std::function<void()> release;
};

class FastReader : public ReaderImpl, public fdds::DataReaderListener {
 public:
  static constexpr size_t kKeptCopyBytes = 1 << 20;
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&raw, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      SampleInfo si;
      si.source_timestamp_ns = info.source_timestamp.to_ns();
      si.reception_steady_ns = steady_ns();
      sink->deliver(raw.bytes.data(), raw.bytes.size(), si);
      // One huge sample (a hostile 8 MB JointState) must not leave this copy that large for
      // good; below the threshold the capacity is kept, so loop samples never allocate here.
      if (raw.bytes.capacity() > kKeptCopyBytes) std::vector<uint8_t>().swap(raw.bytes);
    }
  }
  EndpointStatus status() const override {
    EndpointStatus st;
    fdds::SubscriptionMatchedStatus m;
    if (reader->get_subscription_matched_status(m) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      st.matched = m.current_count;
    fdds::RequestedIncompatibleQosStatus q;
    if (reader->get_requested_incompatible_qos_status(q) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK &&
        q.total_count > 0) {
      st.incompatible_qos = q.total_count;
      st.last_incompatible_policy = qos_policy_name(static_cast<int>(q.last_policy_id));
    }
    st.deadline_missed = deadline_missed.load();
    return st;
  }
  void on_requested_deadline_missed(fdds::DataReader*,
                                    const fdds::RequestedDeadlineMissedStatus&) override {
    deadline_missed.fetch_add(1);
  }
  RawSample raw;
  SampleSink* sink = nullptr;
  fdds::DataReader* reader = nullptr;
  std::function<void()> release;
};

class FastParticipant : public Participant, public fdds::DomainParticipantListener {
 public:
  explicit FastParticipant(const ParticipantOptions& o) : Participant(o) {
    const fdds::DomainParticipantQos pqos = fastdds_participant_qos(o);
    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
        o.domain_id, pqos, this, fdds::StatusMask::none());
    if (!participant_) throw DdsError("Fast DDS: cannot create a participant on domain " +
                                      std::to_string(o.domain_id));
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (!publisher_ || !subscriber_) throw DdsError("Fast DDS: cannot create publisher/subscriber");
  }

  ~FastParticipant() override {
    participant_->set_listener(nullptr);
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  std::unique_ptr<WriterImpl> create_writer(const std::string& ros_topic, const TypeSupport& type,
                                            const QosProfile& qos) override {
    std::lock_guard<std::mutex> lock(entities_mutex_);
    const std::string name = dds_topic_name(ros_topic);
    fdds::Topic* topic = acquire_topic(name, type);
    fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
    apply_common(qos, wq);
    wq.lifespan().duration = to_duration(qos.lifespan_s);
    wq.publish_mode().kind = qos.synchronous_publish ? fdds::SYNCHRONOUS_PUBLISH_MODE
                                                     : fdds::ASYNCHRONOUS_PUBLISH_MODE;
    auto w = std::make_unique<FastWriter>();
    w->writer = publisher_->create_datawriter(topic, wq, w.get(), fdds::StatusMask::all());
    if (!w->writer) {
      release_topic(name);
      throw DdsError("Fast DDS: cannot create a writer on " + ros_topic + " (QoS profile '" +
                     qos.name + "')");
    }
    record_local(EndpointInfo::Kind::writer, name, type.dds_name, w->writer->guid(), qos);
    FastParticipant* self = this;
    fdds::DataWriter* dw = w->writer;
    w->release = [self, dw, name]() {
      std::lock_guard<std::mutex> lock(self->entities_mutex_);
      self->forget_local(guid_string(dw->guid()));
      dw->set_listener(nullptr);
      self->publisher_->delete_datawriter(dw);
      self->release_topic(name);
    };
    return std::unique_ptr<WriterImpl>(new WriterHandle(std::move(w)));
  }

  std::unique_ptr<ReaderImpl> create_reader(const std::string& ros_topic, const TypeSupport& type,
                                            const QosProfile& qos, SampleSink* sink) override {
    std::lock_guard<std::mutex> lock(entities_mutex_);
    const std::string name = dds_topic_name(ros_topic);
    fdds::Topic* topic = acquire_topic(name, type);
    fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
    apply_common(qos, rq);
    rq.lifespan().duration = to_duration(qos.lifespan_s);
    auto r = std::make_unique<FastReader>();
    r->sink = sink;
    r->reader = subscriber_->create_datareader(topic, rq, r.get(), fdds::StatusMask::all());
    if (!r->reader) {
      release_topic(name);
      throw DdsError("Fast DDS: cannot create a reader on " + ros_topic + " (QoS profile '" +
                     qos.name + "')");
    }
    record_local(EndpointInfo::Kind::reader, name, type.dds_name, r->reader->guid(), qos);
    FastParticipant* self = this;
    fdds::DataReader* dr = r->reader;
    r->release = [self, dr, name]() {
      std::lock_guard<std::mutex> lock(self->entities_mutex_);
      self->forget_local(guid_string(dr->guid()));
      dr->set_listener(nullptr);
      self->subscriber_->delete_datareader(dr);
      self->release_topic(name);
    };
    return std::unique_ptr<ReaderImpl>(new ReaderHandle(std::move(r)));
  }

  std::vector<EndpointInfo> endpoints() const override {
    std::lock_guard<std::mutex> lock(graph_mutex_);
    std::vector<EndpointInfo> out;
    for (const auto& kv : local_) out.push_back(kv.second);
    for (const auto& kv : remote_)
      if (!local_.count(kv.first)) out.push_back(kv.second);
    return out;
  }

  // Discovery of remote endpoints through the built-in SEDP topics.
  void on_publisher_discovery(fdds::DomainParticipant*, frtps::rtps::WriterDiscoveryInfo&& info) override {
    const auto& d = info.info;
    on_endpoint(EndpointInfo::Kind::writer, d.guid(), d.topicName().to_string(),
                d.typeName().to_string(), profile_from(d.m_qos),
                info.status == frtps::rtps::WriterDiscoveryInfo::REMOVED_WRITER);
  }
  void on_subscriber_discovery(fdds::DomainParticipant*, frtps::rtps::ReaderDiscoveryInfo&& info) override {
    const auto& d = info.info;
    on_endpoint(EndpointInfo::Kind::reader, d.guid(), d.topicName().to_string(),
                d.typeName().to_string(), profile_from(d.m_qos),
                info.status == frtps::rtps::ReaderDiscoveryInfo::REMOVED_READER);
  }

 private:
  // Handles own the backend objects and delete the DDS entities in their destructor, so the
  // typed layer only sees WriterImpl/ReaderImpl.
  struct WriterHandle : WriterImpl {
    explicit WriterHandle(std::unique_ptr<FastWriter> w) : w_(std::move(w)) {}
    ~WriterHandle() override { w_->release(); }
    bool write(const void* sample) override { return w_->write(sample); }
    EndpointStatus status() const override { return w_->status(); }
    std::unique_ptr<FastWriter> w_;
  };
  struct ReaderHandle : ReaderImpl {
    explicit ReaderHandle(std::unique_ptr<FastReader> r) : r_(std::move(r)) {}
    ~ReaderHandle() override { r_->release(); }
    EndpointStatus status() const override { return r_->status(); }
    std::unique_ptr<FastReader> r_;
  };

  void on_endpoint(EndpointInfo::Kind kind, const frtps::rtps::GUID_t& guid, const std::string& topic,
                   const std::string& type, const QosProfile& qos, bool removed) {
    std::lock_guard<std::mutex> lock(graph_mutex_);
    const std::string key = guid_string(guid);
    if (removed) {
      remote_.erase(key);
      return;
    }
    EndpointInfo e;
    e.kind = kind;
    e.dds_topic = topic;
    e.topic = ros_topic_name(topic);
    e.type_name = type;
    e.guid = key;
    e.vendor = vendor_name(guid.guidPrefix.value[0], guid.guidPrefix.value[1]);
    e.qos = qos;
    remote_[key] = e;
  }

  void record_local(EndpointInfo::Kind kind, const std::string& topic, const std::string& type,
                    const frtps::rtps::GUID_t& guid, const QosProfile& qos) {
    EndpointInfo e;
    e.kind = kind;
    e.dds_topic = topic;
    e.topic = ros_topic_name(topic);
    e.type_name = type;
    e.guid = guid_string(guid);
    e.vendor = vendor_name(guid.guidPrefix.value[0], guid.guidPrefix.value[1]);
    e.local = true;
    e.qos = qos;
    std::lock_guard<std::mutex> lock(graph_mutex_);
    local_[e.guid] = e;
  }

  void forget_local(const std::string& guid) {
    std::lock_guard<std::mutex> lock(graph_mutex_);
    local_.erase(guid);
  }

  fdds::Topic* acquire_topic(const std::string& name, const TypeSupport& type) {
    auto it = topics_.find(name);
    if (it != topics_.end()) {
      if (it->second.type != &type)
        throw DdsError("topic " + ros_topic_name(name) + " is already used with type " +
                       it->second.type->dds_name + ", not " + type.dds_name);
      ++it->second.refs;
      return it->second.topic;
    }
    if (!types_.count(type.dds_name)) {
      fdds::TypeSupport ts(new GenericDataType(type));
      if (ts.register_type(participant_) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        throw DdsError(std::string("Fast DDS: cannot register type ") + type.dds_name);
      types_.insert(type.dds_name);
    }
    fdds::Topic* topic = participant_->create_topic(name, type.dds_name, fdds::TOPIC_QOS_DEFAULT);
    if (!topic) throw DdsError("Fast DDS: cannot create topic " + name);
    topics_[name] = TopicRef{topic, &type, 1};
    return topic;
  }

  void release_topic(const std::string& name) {
    auto it = topics_.find(name);
    if (it == topics_.end()) return;
    if (--it->second.refs == 0) {
      participant_->delete_topic(it->second.topic);
      topics_.erase(it);
    }
  }

  struct TopicRef {
    fdds::Topic* topic;
    const TypeSupport* type;
    int refs;
  };
  // entities_mutex_ guards topics_/types_ and is held while calling Fast DDS; graph_mutex_
  // guards local_/remote_, is taken by discovery callbacks, and is never held across a call
  // into Fast DDS (which may wait for those callbacks).
  std::mutex entities_mutex_;
  mutable std::mutex graph_mutex_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, TopicRef> topics_;
  std::set<std::string> types_;
  std::map<std::string, EndpointInfo> local_;
  std::map<std::string, EndpointInfo> remote_;
};

}  // namespace

std::shared_ptr<Participant> make_fastdds_participant(const ParticipantOptions& options) {
  return std::make_shared<FastParticipant>(options);
}

}  // namespace palpate::dds::detail
