// TopicBridge: every topic with a writer on the domain (either vendor, any process, this
// one's included) whose type palpate knows becomes a Foxglove channel (cdr, ros2msg schema
// from idl/); channels go when their last writer goes. A DDS reader is made only while some
// client subscribes, and forwards each sample's bytes as they came off the wire (the CDR
// encapsulation header included), stamped with their receive time. Transient-local topics
// are latched channels (the server hands the newest sample to each new subscription).
//
// Threads: refresh() runs on the owner's thread (the view's update): it asks the server which
// channels have subscribers and opens or closes readers to match, so a subscription takes
// effect within one refresh. Readers forward on the vendor's delivery threads into
// FoxgloveServer::publish, which never blocks.
#pragma once

#include <palpate/dds/generic.hpp>
#include <palpate/view/foxglove_server.hpp>

#include <map>
#include <memory>
#include <set>
#include <string>

namespace palpate::view {

class TopicBridge {
 public:
  TopicBridge(dds::Participant& participant, FoxgloveServer& server);
  ~TopicBridge();

  /// With `discover`, reads discovery (channels come and go); always matches readers to the
  /// server's subscriptions.
  void refresh(bool discover);

 private:
  struct Channel {
    uint32_t id = 0;
    std::string topic, dds_type;
    dds::QosProfile reader_qos;
    int missing_polls = 0;
    std::unique_ptr<dds::GenericSubscription> reader;
  };
  void discover_channels();
  void open_reader(Channel& channel);

  dds::Participant& participant_;
  FoxgloveServer& server_;
  std::map<std::string, Channel> channels_;  // by topic + '\n' + DDS type
  std::set<std::string> unknown_;  // topics of types palpate does not know, logged once each
};

}  // namespace palpate::view
