#include <palpate/dds/fastdds_qos.hpp>

#include "backends.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/config.h>
#include <fastrtps/utils/IPLocator.h>

#include <filesystem>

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
  if (!o.enclave.empty()) {
#if !HAVE_SECURITY
    throw DdsError("DDS-Security, enclave " + o.enclave + ": this Fast DDS is built without security");
#endif
    // Fast DDS's built-in plugins, by the properties of the DDS-Security specification;
    // it wants file URIs with absolute paths.
    const security::EnclaveFiles& f = o.security_files;
    auto uri = [](const std::string& path) { return "file://" + std::filesystem::absolute(path).string(); };
    auto& props = pqos.properties().properties();
    const std::string auth = "dds.sec.auth.builtin.PKI-DH.", access = "dds.sec.access.builtin.Access-Permissions.";
    props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    props.emplace_back(auth + "identity_ca", uri(f.identity_ca));
    props.emplace_back(auth + "identity_certificate", uri(f.cert));
    props.emplace_back(auth + "private_key", uri(f.key));
    if (!f.key_password.empty()) props.emplace_back(auth + "password", f.key_password);
    props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    props.emplace_back(access + "permissions_ca", uri(f.permissions_ca));
    props.emplace_back(access + "governance", uri(f.governance));
    props.emplace_back(access + "permissions", uri(f.permissions));
    props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    props.emplace_back(detail::kSecurityProperty, detail::kAuthClassId, true);  // propagated
  }
  return pqos;
}

}  // namespace palpate::dds
