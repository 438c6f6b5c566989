// Fast DDS receive guard (used by fastdds_backend.cpp).
// ---- Receive guard: a sample larger than every local reader of its topic takes is refused
// before Fast DDS reassembles it. Fast DDS 2.9 reserves a payload of the declared sample size
// at a DATA_FRAG's first fragment, and what it reserved outlives the sample (see
// FastReader); the guard sees each UDP datagram first (a ChainingTransport over UDPv4), and
// makes a DATA_FRAG of such a sample a PAD submessage, which every receiver skips.

#pragma once

#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>

namespace palpate::dds::detail {

/// Smallest declared sample size the guard asks about; below it nothing is refused (palpate's
/// smallest input bound, kLoopSampleMaxBytes, is 256 KiB).
constexpr uint32_t kGuardFloorBytes = 64 * 1024;

/// The participant's verdict on a fragment of a large sample (true: refuse it). Cleared, under
/// `mutex`, before the participant goes.
struct FragmentJudge {
  std::mutex mutex;
  std::function<bool(const uint8_t* writer_guid16, int64_t sn, uint32_t sample_size)> judge;
};

/// Wraps a UDPv4 descriptor: the transport it creates asks `judge` about every large DATA_FRAG.
struct GuardDescriptor : eprosima::fastdds::rtps::ChainingTransportDescriptor {
  GuardDescriptor(std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> low,
                  std::shared_ptr<FragmentJudge> j)
      : ChainingTransportDescriptor(std::move(low)), judge(std::move(j)) {}
  eprosima::fastdds::rtps::TransportInterface* create_transport() const override;
  std::shared_ptr<FragmentJudge> judge;
};

}  // namespace palpate::dds::detail
