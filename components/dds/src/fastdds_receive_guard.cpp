#include "fastdds_receive_guard.hpp"

#include <palpate/dds/participant.hpp>

#include <fastdds/rtps/network/SenderResource.h>
#include <fastdds/rtps/transport/ChainingTransport.h>

#include <cstring>
#include <vector>

namespace palpate::dds::detail {
namespace {
namespace frtps = eprosima::fastrtps;

class GuardTransport : public eprosima::fastdds::rtps::ChainingTransport {
 public:
  GuardTransport(const eprosima::fastdds::rtps::ChainingTransportDescriptor& d, std::shared_ptr<FragmentJudge> j)
      : ChainingTransport(d), low_descriptor_(d.low_level_descriptor), judge_(std::move(j)) {}

  eprosima::fastdds::rtps::TransportDescriptorInterface* get_configuration() override {
    return low_descriptor_.get();
  }

  bool send(frtps::rtps::SenderResource* low, const frtps::rtps::octet* buffer, uint32_t size,
            frtps::rtps::LocatorsIterator* begin, frtps::rtps::LocatorsIterator* end,
            const std::chrono::steady_clock::time_point& timeout) override {
    return low->send(buffer, size, begin, end, timeout);
  }

  void receive(eprosima::fastdds::rtps::TransportReceiverInterface* next, const frtps::rtps::octet* buffer,
               uint32_t size, const frtps::rtps::Locator_t& local, const frtps::rtps::Locator_t& remote) override {
    next->OnDataReceived(filter(buffer, size), size, local, remote);
  }

 private:
  static uint32_t rd16(const uint8_t* p, bool le) {
    return le ? (p[0] | p[1] << 8) : (p[0] << 8 | p[1]);
  }
  static uint32_t rd32(const uint8_t* p, bool le) {
    return le ? (p[0] | p[1] << 8 | p[2] << 16 | static_cast<uint32_t>(p[3]) << 24)
              : (static_cast<uint32_t>(p[0]) << 24 | p[1] << 16 | p[2] << 8 | p[3]);
  }

  /// The datagram as Fast DDS should see it: itself, or a copy with refused DATA_FRAGs PADded.
  const uint8_t* filter(const uint8_t* buf, uint32_t size) {
    constexpr uint8_t kPad = 0x01, kInfoTs = 0x09, kInfoSrc = 0x0c, kDataFrag = 0x16;
    if (size < 20 || std::memcmp(buf, "RTPS", 4) != 0) return buf;
    uint8_t guid[16];
    std::memcpy(guid, buf + 8, 12);  // the header's GUID prefix, until an INFO_SRC
    thread_local std::vector<uint8_t> copy;  // grows once, to the largest datagram
    uint8_t* out = nullptr;
    uint32_t off = 20;
    while (off + 4 <= size) {
      const uint8_t id = buf[off];
      const bool le = buf[off + 1] & 1;
      const uint32_t len = rd16(buf + off + 2, le);
      const uint32_t body = off + 4;
      const uint32_t end = (len == 0 && id != kPad && id != kInfoTs) ? size : body + len;
      if (end > size) break;
      if (id == kInfoSrc && body + 20 <= end) {
        std::memcpy(guid, buf + body + 8, 12);
      } else if (id == kDataFrag && body + 32 <= end) {
        // extraFlags, octetsToInlineQos, readerId, writerId (+8), writerSN (+12), fragment
        // start, count, size, sampleSize (+28).
        const uint32_t sample = rd32(buf + body + 28, le);
        if (sample > kGuardFloorBytes) {
          std::memcpy(guid + 12, buf + body + 8, 4);
          const int64_t sn = static_cast<int64_t>(static_cast<int32_t>(rd32(buf + body + 12, le))) << 32 |
                             rd32(buf + body + 16, le);
          if (refuse(guid, sn, sample)) {
            if (!out) {
              copy.assign(buf, buf + size);
              out = copy.data();
            }
            out[off] = kPad;
          }
        }
      }
      if (end >= size) break;
      off = end;
    }
    return out ? out : buf;
  }

  /// One verdict per sample and receive thread: the fragments of one sample come in a row.
  bool refuse(const uint8_t* guid, int64_t sn, uint32_t sample) {
    thread_local const GuardTransport* last_guard = nullptr;
    thread_local uint8_t last_guid[16];
    thread_local int64_t last_sn = 0;
    thread_local bool last_refused = false;
    thread_local int64_t last_asked_ns = 0;
    const int64_t now = steady_ns();
    // A sample that is let through is asked about again every 100 ms while it arrives, so a
    // renewal waits for its last fragment (FastParticipant::judge_fragment).
    if (last_guard == this && last_sn == sn && std::memcmp(last_guid, guid, 16) == 0 &&
        (last_refused || now - last_asked_ns < 100'000'000))
      return last_refused;
    bool refused = false;
    {
      std::lock_guard<std::mutex> lock(judge_->mutex);
      if (judge_->judge) refused = judge_->judge(guid, sn, sample);
    }
    last_guard = this;
    std::memcpy(last_guid, guid, 16);
    last_sn = sn;
    last_refused = refused;
    last_asked_ns = now;
    return refused;
  }

  std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> low_descriptor_;
  std::shared_ptr<FragmentJudge> judge_;
};

}  // namespace

eprosima::fastdds::rtps::TransportInterface* GuardDescriptor::create_transport() const {
  return new GuardTransport(*this, judge);
}

}  // namespace palpate::dds::detail
