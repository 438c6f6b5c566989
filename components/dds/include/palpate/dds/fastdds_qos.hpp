// The Fast DDS participant settings palpate uses, in one place: the Fast DDS backend builds its
// participants with them, and raw Fast DDS baselines (the latency benchmark, the allocation
// test's relay) use the same so that they compare like with like. Vendor-specific: only code
// that talks to Fast DDS directly includes this.
#pragma once

#include <palpate/dds/participant.hpp>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <cstdint>
#include <string>

namespace palpate::dds {

/// Socket receive buffer requested per UDP transport. Fast DDS's default is the OS default
/// (208 kB here), less than one point cloud arriving as fragments (docs/dev-notes.md); the
/// kernel caps the request at net.core.rmem_max.
inline constexpr uint32_t kFastDdsSocketBufferBytes = 4u << 20;

/// Loopback: UDP on 127.0.0.1 only and unicast discovery of up to `max_participants_per_domain`
/// peers on 127.0.0.1 (lo has no multicast). Network: UDP on every interface. Shared memory
/// only if `shared_memory` (else no /dev/shm segments). Uses options.name, .transport,
/// .shared_memory and .max_participants_per_domain.
eprosima::fastdds::dds::DomainParticipantQos fastdds_participant_qos(const ParticipantOptions& options);

}  // namespace palpate::dds
