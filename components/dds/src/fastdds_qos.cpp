#include <palpate/dds/fastdds_qos.hpp>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

namespace palpate::dds {

eprosima::fastdds::dds::DomainParticipantQos fastdds_participant_qos(const ParticipantOptions& o) {
  using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
  using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
  eprosima::fastdds::dds::DomainParticipantQos pqos = eprosima::fastdds::dds::PARTICIPANT_QOS_DEFAULT;
  pqos.name(o.name);
  pqos.transport().use_builtin_transports = false;
  auto udp = std::make_shared<UDPv4TransportDescriptor>();
  udp->receiveBufferSize = kFastDdsSocketBufferBytes;
  if (o.transport == Transport::loopback) {
    udp->interfaceWhiteList.push_back("127.0.0.1");
    udp->maxInitialPeersRange = static_cast<uint32_t>(o.max_participants_per_domain);
    eprosima::fastrtps::rtps::Locator_t peer;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    pqos.wire_protocol().builtin.initialPeersList.push_back(peer);
  }
  pqos.transport().user_transports.push_back(udp);
  if (o.shared_memory) pqos.transport().user_transports.push_back(std::make_shared<SharedMemTransportDescriptor>());
  return pqos;
}

}  // namespace palpate::dds
