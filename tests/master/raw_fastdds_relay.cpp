#include "raw_fastdds_relay.hpp"

#include "sensor_msgs/msg/JointStatePubSubTypes.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <palpate/dds/fastdds_qos.hpp>

#include <atomic>

namespace palpate::test {

namespace fdds = eprosima::fastdds::dds;
using JointState = sensor_msgs::msg::dds_::JointState_;

struct RawFastRelay::Impl : fdds::DataReaderListener {
  fdds::DomainParticipant* p = nullptr;
  fdds::TypeSupport type{new sensor_msgs::msg::dds_::JointState_PubSubType()};
  fdds::Publisher* pub = nullptr;
  fdds::Subscriber* sub = nullptr;
  fdds::DataWriter *wa = nullptr, *wb = nullptr;
  fdds::DataReader *ra = nullptr, *rb = nullptr;
  JointState sample, rx_a, rx_b;
  std::atomic<unsigned long> relayed{0}, received_b{0};

  struct BListener : fdds::DataReaderListener {
    Impl* self;
    void on_data_available(fdds::DataReader* r) override {
      fdds::SampleInfo info;
      while (r->take_next_sample(&self->rx_b, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        if (info.valid_data) self->received_b.fetch_add(1);
    }
  } b_listener;

  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (r->take_next_sample(&rx_a, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      for (auto& e : rx_a.effort()) e += 1.0;  // "compute" something
      wb->write(&rx_a);
      relayed.fetch_add(1);
    }
  }
};

RawFastRelay::RawFastRelay(int domain, const std::string& a, const std::string& b) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.b_listener.self = &m;
  // Configured exactly like palpate's Fast DDS participants, so the comparison is fair.
  palpate::dds::ParticipantOptions o;
  o.name = "raw_fastdds_relay";
  m.p = fdds::DomainParticipantFactory::get_instance()->create_participant(domain, palpate::dds::fastdds_participant_qos(o));
  m.type.register_type(m.p);
  fdds::Topic* ta = m.p->create_topic(a, m.type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::Topic* tb = m.p->create_topic(b, m.type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  m.pub = m.p->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  m.sub = m.p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  auto setup = [](auto& qos, bool reliable) {
    qos.reliability().kind = reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 1;
    if (!reliable) qos.deadline().period = eprosima::fastrtps::Duration_t(0, 10000000);
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    qos.data_sharing().off();
  };
  fdds::DataWriterQos wqa = fdds::DATAWRITER_QOS_DEFAULT, wqb = fdds::DATAWRITER_QOS_DEFAULT;
  fdds::DataReaderQos rqa = fdds::DATAREADER_QOS_DEFAULT, rqb = fdds::DATAREADER_QOS_DEFAULT;
  setup(wqa, false);
  setup(rqa, false);
  setup(wqb, true);
  setup(rqb, true);
  m.wa = m.pub->create_datawriter(ta, wqa);
  m.wb = m.pub->create_datawriter(tb, wqb);
  m.ra = m.sub->create_datareader(ta, rqa, &m);
  m.rb = m.sub->create_datareader(tb, rqb, &m.b_listener);
  m.sample.name(std::vector<std::string>{"a", "b", "c", "d", "e", "f", "g"});
  m.sample.position({0.1, 0.3, -0.2, 0.4, 0.1, 0.0, 0.2});
  m.sample.velocity(std::vector<double>(7, 0.01));
  m.sample.effort(std::vector<double>(7, 0.0));
}

RawFastRelay::~RawFastRelay() {
  Impl& m = *impl_;
  m.ra->set_listener(nullptr);
  m.rb->set_listener(nullptr);
  m.p->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(m.p);
}

bool RawFastRelay::matched() const {
  fdds::PublicationMatchedStatus a, b;
  impl_->wa->get_publication_matched_status(a);
  impl_->wb->get_publication_matched_status(b);
  return a.current_count > 0 && b.current_count > 0;
}

void RawFastRelay::publish_a(unsigned stamp_ns) {
  impl_->sample.header().stamp().nanosec(stamp_ns);
  impl_->wa->write(&impl_->sample);
}

unsigned long RawFastRelay::relayed() const { return impl_->relayed.load(); }
unsigned long RawFastRelay::received_b() const { return impl_->received_b.load(); }

}  // namespace palpate::test
