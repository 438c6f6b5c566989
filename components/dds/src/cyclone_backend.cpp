// Cyclone DDS backend: forwards to Cyclone's C API; samples travel as palpate serdata
// (cyclone_sertype.cpp), so the bytes are those of palpate's one serializer.
#include "backends.hpp"
#include "cyclone_sertype.hpp"

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>

namespace palpate::dds::detail {
namespace {

std::string rc_text(dds_return_t rc) { return std::string(dds_strretcode(rc)); }

dds_duration_t to_duration(double seconds) {
  if (seconds <= 0 || !std::isfinite(seconds)) return DDS_INFINITY;
  return static_cast<dds_duration_t>(seconds * 1e9);
}

double from_duration(dds_duration_t d) { return d == DDS_INFINITY ? 0 : d * 1e-9; }

dds_qos_t* make_qos(const QosProfile& p, bool writer) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, p.reliability == Reliability::reliable ? DDS_RELIABILITY_RELIABLE
                                                                  : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_MSECS(100));
  dds_qset_durability(q, p.durability == Durability::transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                      : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, p.history == History::keep_all ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST,
                   p.depth);
  dds_qset_deadline(q, to_duration(p.deadline_s));
  dds_qset_liveliness(q, p.liveliness == Liveliness::manual_by_topic ? DDS_LIVELINESS_MANUAL_BY_TOPIC
                                                                      : DDS_LIVELINESS_AUTOMATIC,
                      to_duration(p.lease_s));
  if (writer) dds_qset_lifespan(q, to_duration(p.lifespan_s));
  // Plain CDR (XCDR1), what ROS 2 and Fast DDS use for these types.
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  return q;
}

QosProfile profile_from(const dds_qos_t* q) {
  QosProfile p;
  p.name = "discovered";
  p.depth = 0;
  dds_reliability_kind_t rk;
  dds_duration_t blocking;
  if (dds_qget_reliability(q, &rk, &blocking))
    p.reliability = rk == DDS_RELIABILITY_RELIABLE ? Reliability::reliable : Reliability::best_effort;
  dds_durability_kind_t dk;
  if (dds_qget_durability(q, &dk))
    p.durability = dk == DDS_DURABILITY_VOLATILE ? Durability::volatile_ : Durability::transient_local;
  dds_duration_t deadline;
  if (dds_qget_deadline(q, &deadline)) p.deadline_s = from_duration(deadline);
  dds_liveliness_kind_t lk;
  dds_duration_t lease;
  if (dds_qget_liveliness(q, &lk, &lease)) {
    p.liveliness = lk == DDS_LIVELINESS_MANUAL_BY_TOPIC ? Liveliness::manual_by_topic : Liveliness::automatic;
    p.lease_s = from_duration(lease);
  }
  return p;
}

/// Cyclone's <Security> element: its built-in plugins (found without a path) on the files.
std::string security_xml(const security::EnclaveFiles& f) {
  auto uri = [](const std::string& path) {
    return "file:" + security::xml_escape(std::filesystem::absolute(path).string());
  };
  std::string x = "<Security><Authentication>";
  x += "<IdentityCertificate>" + uri(f.cert) + "</IdentityCertificate>";
  x += "<IdentityCA>" + uri(f.identity_ca) + "</IdentityCA>";
  x += "<PrivateKey>" + uri(f.key) + "</PrivateKey>";
  if (!f.key_password.empty()) x += "<Password>" + security::xml_escape(f.key_password) + "</Password>";
  x += "</Authentication><AccessControl>";
  x += "<Governance>" + uri(f.governance) + "</Governance>";
  x += "<PermissionsCA>" + uri(f.permissions_ca) + "</PermissionsCA>";
  x += "<Permissions>" + uri(f.permissions) + "</Permissions>";
  x += "</AccessControl></Security>";
  return x;
}

}  // namespace

std::string cyclone_domain_config(const ParticipantOptions& o, const char* env_uri) {
  if (o.transport != Transport::loopback && o.enclave.empty()) return "";
  std::string xml = "<CycloneDDS><Domain id=\"any\">";
  if (o.transport == Transport::loopback)
    xml +=
        "<General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
        "<AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
        "<MaxAutoParticipantIndex>" + std::to_string(o.max_participants_per_domain - 1) +
        "</MaxAutoParticipantIndex>"
        "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>";
  if (!o.enclave.empty()) xml += security_xml(o.security_files);
  xml += "</Domain></CycloneDDS>";
  if (o.transport != Transport::loopback && env_uri && *env_uri) return std::string(env_uri) + "," + xml;
  return xml;
}

namespace {

/// Cyclone configures a domain once per process; palpate's loopback settings go there.
class DomainRegistry {
 public:
  static DomainRegistry& instance() {
    static DomainRegistry r;
    return r;
  }
  void acquire(const ParticipantOptions& o) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& entry = domains_[o.domain_id];
    if (entry.refs++ > 0) {
      if (entry.enclave != o.enclave) {
        --entry.refs;
        throw DdsError("Cyclone DDS secures a domain per process: domain " + std::to_string(o.domain_id) +
                       " already runs with enclave '" + entry.enclave + "', not '" + o.enclave + "'");
      }
      return;
    }
    entry.enclave = o.enclave;
    const std::string config = cyclone_domain_config(o, std::getenv("CYCLONEDDS_URI"));
    if (config.empty()) return;
    const dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(o.domain_id), config.c_str());
    if (d == DDS_RETCODE_PRECONDITION_NOT_MET && !o.enclave.empty()) {
      // The domain exists already (a participant made outside palpate's layer): it would run
      // with that configuration, unsecured. Nothing starts half-secured.
      --entry.refs;
      throw DdsError("Cyclone DDS: domain " + std::to_string(o.domain_id) +
                     " already exists in this process without DDS-Security; cannot secure enclave " + o.enclave);
    }
    if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET) {
      --entry.refs;
      throw DdsError("Cyclone DDS: cannot configure domain " + std::to_string(o.domain_id) +
                     ": " + rc_text(d));
    }
    entry.handle = d > 0 ? d : 0;
  }
  void release(int domain_id) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = domains_.find(domain_id);
    if (it == domains_.end()) return;
    if (--it->second.refs == 0) {
      if (it->second.handle > 0) dds_delete(it->second.handle);
      domains_.erase(it);
    }
  }

 private:
  struct Entry {
    int refs = 0;
    dds_entity_t handle = 0;
    std::string enclave;
  };
  std::mutex mutex_;
  std::map<int, Entry> domains_;
};

class CycloneWriter : public WriterImpl {
 public:
  ~CycloneWriter() override {
    if (writer > 0) dds_delete(writer);
    if (topic > 0) dds_delete(topic);
  }
  bool write(const void* sample) override { return dds_write(writer, sample) == DDS_RETCODE_OK; }
  bool wait_for_acknowledgments(double timeout_s) override {
    return dds_wait_for_acks(writer, static_cast<dds_duration_t>(timeout_s * 1e9)) == DDS_RETCODE_OK;
  }

  EndpointStatus status() const override {
    EndpointStatus st;
    dds_publication_matched_status_t m;
    if (dds_get_publication_matched_status(writer, &m) == DDS_RETCODE_OK) st.matched = static_cast<int>(m.current_count);
    dds_offered_incompatible_qos_status_t q;
    if (dds_get_offered_incompatible_qos_status(writer, &q) == DDS_RETCODE_OK && q.total_count > 0) {
      st.incompatible_qos = q.total_count;
      st.last_incompatible_policy = qos_policy_name(static_cast<int>(q.last_policy_id));
    }
    st.deadline_missed = deadline_missed.load();
    return st;
  }
  static void on_deadline(dds_entity_t, const dds_offered_deadline_missed_status_t, void* arg) {
    static_cast<CycloneWriter*>(arg)->deadline_missed.fetch_add(1);
  }
  dds_entity_t topic = 0;
  dds_entity_t writer = 0;
};

class CycloneReader : public ReaderImpl {
 public:
  ~CycloneReader() override {
    // dds_delete waits for a listener that is running, so no delivery follows.
    if (reader > 0) dds_delete(reader);
    if (topic > 0) dds_delete(topic);
  }
  static void on_data(dds_entity_t reader, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    ddsi_serdata* sd = nullptr;
    dds_sample_info_t info;
    while (dds_takecdr(reader, &sd, 1, &info, DDS_ANY_STATE) == 1) {
      if (info.valid_data) {
        const auto* d = reinterpret_cast<const CycloneSerdata*>(sd);
        SampleInfo si;
        si.source_timestamp_ns = info.source_timestamp;
        si.reception_steady_ns = steady_ns();
        self->sink->deliver(d->bytes(), d->size, si);
      }
      ddsi_serdata_unref(sd);
    }
  }
  EndpointStatus status() const override {
    EndpointStatus st;
    dds_subscription_matched_status_t m;
    if (dds_get_subscription_matched_status(reader, &m) == DDS_RETCODE_OK) st.matched = static_cast<int>(m.current_count);
    dds_requested_incompatible_qos_status_t q;
    if (dds_get_requested_incompatible_qos_status(reader, &q) == DDS_RETCODE_OK && q.total_count > 0) {
      st.incompatible_qos = q.total_count;
      st.last_incompatible_policy = qos_policy_name(static_cast<int>(q.last_policy_id));
    }
    st.deadline_missed = deadline_missed.load();
    return st;
  }
  static void on_deadline(dds_entity_t, const dds_requested_deadline_missed_status_t, void* arg) {
    static_cast<CycloneReader*>(arg)->deadline_missed.fetch_add(1);
  }
  SampleSink* sink = nullptr;
  dds_entity_t topic = 0;
  dds_entity_t reader = 0;
};

class CycloneParticipant : public Participant {
 public:
  explicit CycloneParticipant(const ParticipantOptions& o) : Participant(o) {
    DomainRegistry::instance().acquire(o);
    dds_qos_t* q = dds_create_qos();
    dds_qset_entity_name(q, o.name.c_str());
    // Cyclone does not propagate a participant property set here, so its secured participants
    // announce it in USER_DATA ("key=value;", as ROS 2 writes its enclave there).
    const std::string announce = security_user_data();
    if (!o.enclave.empty()) dds_qset_userdata(q, announce.data(), announce.size());
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(o.domain_id), q, nullptr);
    dds_delete_qos(q);
    if (participant_ < 0) {
      DomainRegistry::instance().release(o.domain_id);
      throw DdsError("Cyclone DDS: cannot create a participant on domain " +
                     std::to_string(o.domain_id) + ": " + rc_text(participant_));
    }
    dds_listener_t* l = dds_create_listener(this);
    dds_lset_data_available(l, &CycloneParticipant::on_builtin_writers);
    pub_reader_ = dds_create_reader(participant_, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, l);
    dds_lset_data_available(l, &CycloneParticipant::on_builtin_readers);
    sub_reader_ = dds_create_reader(participant_, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, l);
    if (o.enclave.empty()) {  // unsecured: watch for secured palpate participants (see on_participants)
      dds_lset_data_available(l, &CycloneParticipant::on_participants);
      participant_reader_ = dds_create_reader(participant_, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, l);
    }
    dds_delete_listener(l);
    if (pub_reader_ < 0 || sub_reader_ < 0 || participant_reader_ < 0) {
      dds_delete(participant_);
      DomainRegistry::instance().release(o.domain_id);
      throw DdsError("Cyclone DDS: cannot read the built-in discovery topics");
    }
  }

  ~CycloneParticipant() override {
    dds_delete(participant_);
    DomainRegistry::instance().release(options_.domain_id);
  }

  std::unique_ptr<WriterImpl> create_writer(const std::string& ros_topic, const TypeSupport& type,
                                            const QosProfile& qos) override {
    auto w = std::make_unique<CycloneWriter>();
    w->topic = make_topic(ros_topic, type);
    dds_qos_t* q = make_qos(qos, true);
    dds_listener_t* l = dds_create_listener(w.get());
    dds_lset_offered_deadline_missed(l, &CycloneWriter::on_deadline);
    w->writer = dds_create_writer(participant_, w->topic, q, l);
    dds_delete_listener(l);
    dds_delete_qos(q);
    if (w->writer < 0)
      throw DdsError("Cyclone DDS: cannot create a writer on " + ros_topic + " (QoS profile '" +
                     qos.name + "'): " + rc_text(w->writer) + refusal_hint());
    return w;
  }

  std::unique_ptr<ReaderImpl> create_reader(const std::string& ros_topic, const TypeSupport& type,
                                            const QosProfile& qos, SampleSink* sink) override {
    auto r = std::make_unique<CycloneReader>();
    r->sink = sink;
    r->topic = make_topic(ros_topic, type);
    dds_qos_t* q = make_qos(qos, false);
    dds_listener_t* l = dds_create_listener(r.get());
    dds_lset_data_available(l, &CycloneReader::on_data);
    dds_lset_requested_deadline_missed(l, &CycloneReader::on_deadline);
    r->reader = dds_create_reader(participant_, r->topic, q, l);
    dds_delete_listener(l);
    dds_delete_qos(q);
    if (r->reader < 0)
      throw DdsError("Cyclone DDS: cannot create a reader on " + ros_topic + " (QoS profile '" +
                     qos.name + "'): " + rc_text(r->reader) + refusal_hint());
    // Samples that arrived before the listener was attached (transient-local history).
    CycloneReader::on_data(r->reader, r.get());
    return r;
  }

  std::vector<EndpointInfo> endpoints() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<EndpointInfo> out;
    for (const auto& kv : endpoints_) out.push_back(kv.second);
    return out;
  }

 private:
  dds_entity_t make_topic(const std::string& ros_topic, const TypeSupport& type) {
    const std::string name = dds_topic_name(ros_topic);
    ddsi_sertype* st = make_cyclone_sertype(type);
    const dds_entity_t t = dds_create_topic_sertype(participant_, name.c_str(), &st, nullptr, nullptr, nullptr);
    if (t < 0) {
      ddsi_sertype_unref(st);
      throw DdsError("Cyclone DDS: cannot create topic " + ros_topic + " with type " +
                     type.dds_name + ": " + rc_text(t) + refusal_hint());
    }
    return t;
  }

  // An unsecured participant in a secured graph sees the secured participants announce
  // themselves (SPDP stays clear) and nothing else. Cyclone's participant topic carries no
  // identity token, so the secured palpate participants' property tells it: say so once.
  static void on_participants(dds_entity_t reader, void* arg) {
    auto* self = static_cast<CycloneParticipant*>(arg);
    void* samples[8] = {nullptr};
    dds_sample_info_t infos[8];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, 8, 8);
      if (n <= 0) break;
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
        const std::string auth = announced_auth(p->qos);
        if (!auth.empty() && !self->warned_secured_peer_.exchange(true)) {
          char* name = nullptr;
          dds_qget_entity_name(p->qos, &name);
          std::cerr << unsecured_peer_warning(name ? name : "?", self->options_.domain_id, auth) << std::endl;
          dds_free(name);
        }
      }
      dds_return_loan(reader, samples, n);
    }
  }

  // The authentication a secured palpate participant announces: Fast DDS's in a propagated
  // property, Cyclone's in USER_DATA. "" if none.
  static std::string announced_auth(const dds_qos_t* qos) {
    if (!qos) return "";
    std::string auth;
    char* prop = nullptr;
    if (dds_qget_prop(qos, kSecurityProperty, &prop) && prop) auth = prop;
    dds_free(prop);
    void* data = nullptr;
    size_t size = 0;
    if (auth.empty() && dds_qget_userdata(qos, &data, &size) && data)
      auth = auth_from_user_data(std::string(static_cast<const char*>(data), size));
    dds_free(data);
    return auth;
  }

  static void on_builtin_writers(dds_entity_t reader, void* arg) {
    static_cast<CycloneParticipant*>(arg)->on_builtin(reader, EndpointInfo::Kind::writer);
  }
  static void on_builtin_readers(dds_entity_t reader, void* arg) {
    static_cast<CycloneParticipant*>(arg)->on_builtin(reader, EndpointInfo::Kind::reader);
  }
  void on_builtin(dds_entity_t reader, EndpointInfo::Kind kind) {
    CycloneParticipant* self = this;
    void* samples[8] = {nullptr};
    dds_sample_info_t infos[8];
    dds_guid_t own;
    const bool have_own = dds_get_guid(self->participant_, &own) == DDS_RETCODE_OK;
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, 8, 8);
      if (n <= 0) break;
      std::lock_guard<std::mutex> lock(self->mutex_);
      for (dds_return_t i = 0; i < n; ++i) {
        const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
        const std::string key = guid_hex(e->key.v);
        if (infos[i].instance_state != DDS_IST_ALIVE) {
          self->endpoints_.erase(key);
          continue;
        }
        if (!infos[i].valid_data) continue;
        EndpointInfo info;
        info.kind = kind;
        info.dds_topic = e->topic_name ? e->topic_name : "";
        info.topic = ros_topic_name(info.dds_topic);
        info.type_name = e->type_name ? e->type_name : "";
        info.guid = key;
        info.vendor = vendor_name(e->key.v[0], e->key.v[1]);
        info.local = have_own && std::memcmp(e->participant_key.v, own.v, 12) == 0;
        if (e->qos) info.qos = profile_from(e->qos);
        self->endpoints_[key] = info;
      }
      dds_return_loan(reader, samples, n);
    }
  }

  dds_entity_t participant_ = 0;
  dds_entity_t pub_reader_ = 0;
  dds_entity_t sub_reader_ = 0;
  dds_entity_t participant_reader_ = 0;  // unsecured only
  std::atomic<bool> warned_secured_peer_{false};
  mutable std::mutex mutex_;
  std::map<std::string, EndpointInfo> endpoints_;
};

}  // namespace

std::shared_ptr<Participant> make_cyclone_participant(const ParticipantOptions& options) {
  return std::make_shared<CycloneParticipant>(options);
}

}  // namespace palpate::dds::detail
