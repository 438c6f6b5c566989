// Fast DDS backend: forwards to eProsima's DDS API. The only type code is GenericDataType,
// which adapts a palpate TypeSupport to Fast DDS's TopicDataType.
#include "backends.hpp"
#include "fastdds_receive_guard.hpp"
#include "fastdds_types.hpp"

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
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <palpate/dds/fastdds_qos.hpp>

#include <malloc.h>

#include <atomic>
#include <iostream>
#include <chrono>
#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <array>
#include <cstring>
#include <map>
#include <set>
#include <mutex>
#include <thread>
#include <vector>

namespace palpate::dds::detail {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps;

using fastdds_types::apply_common;
using fastdds_types::GenericDataType;
using fastdds_types::guid_string;
using fastdds_types::profile_from;
using fastdds_types::RawSample;
using fastdds_types::to_duration;

class FastWriter : public WriterImpl, public fdds::DataWriterListener {
 public:
  bool write(const void* sample) override {
    // DataWriter::write(void*) returns bool in Fast DDS 2.9.
    return writer->write(const_cast<void*>(sample));
  }
  bool wait_for_acknowledgments(double timeout_s) override {
    return writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(timeout_s)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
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
      if (raw.bytes.capacity() > kKeptCopyBytes) {
        std::vector<uint8_t>().swap(raw.bytes);
        release_freed_memory_soon();
        uint8_t g[16];
        const auto& wg = info.sample_identity.writer_guid();
        std::memcpy(g, wg.guidPrefix.value, 12);
        std::memcpy(g + 12, wg.entityId.value, 4);
        if (renew) renew(this, si.reception_steady_ns + kRenewAfterBigNs, g, info.sample_identity.sequence_number().to64long());
      }
    }
  }
  // Fast DDS 2.9 keeps what a huge sample made it allocate: each entry of a reader's payload
  // pool stays as large as the largest sample it held (PREALLOCATED_WITH_REALLOC), and a
  // StatelessReader drops a departed writer's half-reassembled sample without releasing it
  // (matched_writer_remove forgets RemoteWriterInfo_t::fragmented_change). Only deleting the
  // reader frees them, so the vendor reader is renewed (FastParticipant::renew)
  // kRenewAfterBigNs after the last fragment (GuardTransport) or delivery of a sample over
  // kKeptCopyBytes that it took.
  static constexpr int64_t kRenewAfterBigNs = 1'000'000'000;
  EndpointStatus status() const override {
    EndpointStatus st;
    std::lock_guard<std::mutex> lock(reader_mutex);
    if (!reader) return st;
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
  mutable std::mutex reader_mutex;  ///< guards `reader` against a renewal, for status()
  fdds::DataReader* reader = nullptr;
  /// Asks the participant to renew this reader at `due_ns` or later; for a large sample
  /// (writer GUID, sequence number), once: the sample a transient-local reader gets again
  /// after its renewal does not ask again.
  std::function<void(FastReader*, int64_t due_ns, const uint8_t* guid16, int64_t sn)> renew;
  struct SampleMark {
    int64_t sn = 0;
    bool renewed = false;  ///< a renewal came after this sample
  };
  std::map<std::array<uint8_t, 16>, SampleMark> big_samples;  ///< per writer; renew_mutex_
  std::map<std::array<uint8_t, 16>, int64_t> refused;         ///< per writer, the last counted; renew_mutex_
  std::function<void()> release;
  // What a renewal needs.
  std::string name;
  std::string type_name;
  QosProfile profile;
  uint64_t renewals = 0;
};

class FastParticipant : public Participant, public fdds::DomainParticipantListener {
 public:
  explicit FastParticipant(const ParticipantOptions& o) : Participant(o) {
    fdds::DomainParticipantQos pqos = fastdds_participant_qos(o);
    judge_->judge = [this](const uint8_t* guid16, int64_t sn, uint32_t size) {
      return judge_fragment(guid16, sn, size);
    };
    for (auto& t : pqos.transport().user_transports)
      if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t))
        t = std::make_shared<GuardDescriptor>(t, judge_);
    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
        o.domain_id, pqos, this, fdds::StatusMask::none());
    if (!participant_) throw DdsError("Fast DDS: cannot create a participant on domain " +
                                      std::to_string(o.domain_id));
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (!publisher_ || !subscriber_) throw DdsError("Fast DDS: cannot create publisher/subscriber");
    renewer_ = std::thread([this] { run_renewals(); });
  }

  ~FastParticipant() override {
    {
      std::lock_guard<std::mutex> lock(judge_->mutex);
      judge_->judge = nullptr;
    }
    {
      std::lock_guard<std::mutex> lock(renew_mutex_);
      stopping_ = true;
    }
    renew_cv_.notify_all();
    renewer_.join();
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
                     qos.name + "')" + refusal_hint());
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
    r->name = name;
    r->type_name = type.dds_name;
    r->profile = qos;
    FastParticipant* self = this;
    FastReader* fr = r.get();
    r->renew = [self](FastReader* which, int64_t due_ns, const uint8_t* guid16, int64_t sn) {
      self->request_renewal(which, due_ns, guid16, sn);
    };
    {
      // Before the vendor reader exists, so its listener never sees `renew` change; a renewal
      // asked for before `reader` is set finds no reader and does nothing.
      std::lock_guard<std::mutex> lock(renew_mutex_);
      readers_.insert(fr);
    }
    {
      fdds::DataReader* dr = subscriber_->create_datareader(topic, rq, fr, fdds::StatusMask::all());
      std::lock_guard<std::mutex> rl(fr->reader_mutex);
      fr->reader = dr;
    }
    if (!r->reader) {
      {
        std::lock_guard<std::mutex> lock(renew_mutex_);
        readers_.erase(fr);
        pending_renewals_.erase(fr);
      }
      release_topic(name);
      throw DdsError("Fast DDS: cannot create a reader on " + ros_topic + " (QoS profile '" +
                     qos.name + "')" + refusal_hint());
    }
    record_local(EndpointInfo::Kind::reader, name, type.dds_name, r->reader->guid(), qos);
    r->release = [self, fr, name]() {
      {
        std::lock_guard<std::mutex> lock(self->renew_mutex_);
        self->readers_.erase(fr);
        self->pending_renewals_.erase(fr);
      }
      std::lock_guard<std::mutex> lock(self->entities_mutex_);
      fdds::DataReader* dr = fr->reader;
      {
        std::lock_guard<std::mutex> rl(fr->reader_mutex);
        fr->reader = nullptr;
      }
      if (dr) {
        self->forget_local(guid_string(dr->guid()));
        dr->set_listener(nullptr);
        self->subscriber_->delete_datareader(dr);
      }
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

  // An unsecured participant in a secured graph hears the secured participants announce
  // themselves (SPDP stays clear) and nothing else: say so once, with the reason, since the
  // secured side drops it without a word (allow_unauthenticated_participants false).
  void on_participant_discovery(fdds::DomainParticipant*, frtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (!options_.enclave.empty() || info.status != frtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT)
      return;
    const std::string auth = info.info.identity_token_.class_id();
    if (auth.empty() || warned_secured_peer_.exchange(true)) return;
    std::cerr << unsecured_peer_warning(info.info.m_participantName.to_string(), options_.domain_id, auth) << std::endl;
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
    bool wait_for_acknowledgments(double timeout_s) override { return w_->wait_for_acknowledgments(timeout_s); }
    EndpointStatus status() const override { return w_->status(); }
    std::unique_ptr<FastWriter> w_;
  };
  struct ReaderHandle : ReaderImpl {
    explicit ReaderHandle(std::unique_ptr<FastReader> r) : r_(std::move(r)) {}
    ~ReaderHandle() override { r_->release(); }
    EndpointStatus status() const override { return r_->status(); }
    std::unique_ptr<FastReader> r_;
  };

  // Renewal of a reader (FastReader): off the vendor's threads (a reader cannot be deleted
  // from its own listener), on this participant's renewer thread, at `due_ns` or later.
  void request_renewal(FastReader* r, int64_t due_ns, const uint8_t* guid16, int64_t sn) {
    {
      std::lock_guard<std::mutex> lock(renew_mutex_);
      if (!readers_.count(r)) return;
      if (guid16 && !note_big_nts(r, guid16, sn)) return;
      int64_t& due = pending_renewals_[r];
      due = std::max(due, due_ns);
    }
    renew_cv_.notify_all();
  }

  /// True if a large sample (guid16, sn) should (still) lead to a renewal of r: new, or still
  /// arriving and not renewed after. renew_mutex_ held.
  static bool note_big_nts(FastReader* r, const uint8_t* guid16, int64_t sn) {
    std::array<uint8_t, 16> key;
    std::memcpy(key.data(), guid16, 16);
    FastReader::SampleMark& m = r->big_samples[key];
    if (sn > m.sn) {
      m.sn = sn;
      m.renewed = false;
      return true;
    }
    return sn == m.sn && !m.renewed;
  }

  /// GuardTransport's question, on a receive thread: refuse this fragment of a sample of
  /// `size` bytes from that writer? Yes if every local reader of its topic takes less (each
  /// counts the sample once as oversized); else the readers that take it are renewed
  /// kRenewAfterBigNs after its last fragment if it is over kKeptCopyBytes.
  bool judge_fragment(const uint8_t* guid16, int64_t sn, uint32_t size) {
    std::string topic;
    {
      std::lock_guard<std::mutex> lock(graph_mutex_);
      auto it = remote_.find(guid_hex(guid16));
      if (it == remote_.end()) return false;  // not matched: Fast DDS drops it anyway
      topic = it->second.dds_topic;
    }
    bool any = false, taken = false, renewals = false;
    const int64_t due_ns = steady_ns() + FastReader::kRenewAfterBigNs;
    {
      std::lock_guard<std::mutex> lock(renew_mutex_);
      for (FastReader* r : readers_) {
        if (r->name != topic) continue;
        any = true;
        if (size > r->sink->max_sample_bytes()) {
          std::array<uint8_t, 16> key;
          std::memcpy(key.data(), guid16, 16);
          auto ins = r->refused.emplace(key, sn);
          if (ins.second || sn > ins.first->second) {
            ins.first->second = sn;
            r->sink->oversized();
          }
        } else {
          taken = true;
          if (size > FastReader::kKeptCopyBytes && note_big_nts(r, guid16, sn)) {
            int64_t& due = pending_renewals_[r];
            due = std::max(due, due_ns);
            renewals = true;
          }
        }
      }
    }
    if (renewals) renew_cv_.notify_all();
    return any && !taken;
  }

  void run_renewals() {
    std::unique_lock<std::mutex> lock(renew_mutex_);
    for (;;) {
      if (stopping_) return;
      if (pending_renewals_.empty()) {
        renew_cv_.wait(lock);
        continue;
      }
      int64_t first = std::numeric_limits<int64_t>::max();
      for (const auto& kv : pending_renewals_) first = std::min(first, kv.second);
      const int64_t now = steady_ns();
      if (first > now) {
        renew_cv_.wait_for(lock, std::chrono::nanoseconds(first - now));
        continue;
      }
      std::vector<FastReader*> due;
      for (auto it = pending_renewals_.begin(); it != pending_renewals_.end();) {
        if (it->second <= now) {
          due.push_back(it->first);
          it = pending_renewals_.erase(it);
        } else {
          ++it;
        }
      }
      // entities_mutex_ is taken before renew_mutex_ (renew() checks readers_ again under it).
      lock.unlock();
      for (FastReader* r : due) renew(r);
      // What the old readers held is free now, but this process keeps freed blocks in its heap
      // (apply_process_settings), in whichever arena the vendor's receive thread used: give
      // them back now, and once more after what the components free in reply (a displaced
      // slot, a worker's copy).
      malloc_trim(0);
      release_freed_memory_soon();
      lock.lock();
    }
  }

  /// Deletes the reader's vendor reader and creates it again, same topic, QoS and listener.
  /// The old one goes first: its payload pool is per topic and freed with its last reader,
  /// and with it the entries a huge sample enlarged and any half-reassembled sample Fast DDS
  /// lost track of. Samples arriving in between (well under a millisecond here) are lost.
  void renew(FastReader* r) {
    std::lock_guard<std::mutex> lock(entities_mutex_);
    {
      std::lock_guard<std::mutex> rl(renew_mutex_);
      if (!readers_.count(r)) return;  // released meanwhile
    }
    fdds::DataReader* old = r->reader;
    if (!old) return;
    const fdds::DataReaderQos q = old->get_qos();
    fdds::TopicDescription* topic = const_cast<fdds::TopicDescription*>(old->get_topicdescription());
    {
      std::lock_guard<std::mutex> rl(r->reader_mutex);
      r->reader = nullptr;
    }
    forget_local(guid_string(old->guid()));
    old->set_listener(nullptr);
    subscriber_->delete_datareader(old);
    fdds::DataReader* fresh = subscriber_->create_datareader(topic, q, r, fdds::StatusMask::all());
    if (!fresh) return;  // status() reports it unmatched from now on
    {
      std::lock_guard<std::mutex> rl(r->reader_mutex);
      r->reader = fresh;
    }
    ++r->renewals;
    {
      std::lock_guard<std::mutex> rl(renew_mutex_);
      for (auto& kv : r->big_samples) kv.second.renewed = true;
    }

    record_local(EndpointInfo::Kind::reader, r->name, r->type_name, fresh->guid(), r->profile);
  }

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
    if (!topic) throw DdsError("Fast DDS: cannot create topic " + name + refusal_hint());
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
  std::atomic<bool> warned_secured_peer_{false};
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, TopicRef> topics_;
  std::set<std::string> types_;
  std::map<std::string, EndpointInfo> local_;
  std::map<std::string, EndpointInfo> remote_;
  // Reader renewals; renew_mutex_ guards readers_, pending_renewals_ and stopping_.
  std::mutex renew_mutex_;
  std::condition_variable renew_cv_;
  std::set<FastReader*> readers_;
  std::map<FastReader*, int64_t> pending_renewals_;  ///< reader → when to renew it (steady_ns)
  bool stopping_ = false;
  std::thread renewer_;
  std::shared_ptr<FragmentJudge> judge_ = std::make_shared<FragmentJudge>();
};

}  // namespace

std::shared_ptr<Participant> make_fastdds_participant(const ParticipantOptions& options) {
  return std::make_shared<FastParticipant>(options);
}

}  // namespace palpate::dds::detail
