// Message stamps (builtin_interfaces/Time) ↔ nanoseconds on CLOCK_REALTIME (dds::now_ns()).
#pragma once

#include <palpate/msgs.hpp>

#include <cstdint>

namespace palpate {

inline int64_t to_ns(const builtin_interfaces::msg::dds_::Time_& t) {
  return static_cast<int64_t>(t.sec()) * 1000000000LL + t.nanosec();
}

/// A stamp more than this from the receiver's clock, either way, is not a measurement of now:
/// the loop already needs the hosts' clocks within its 20 ms input deadline (mtm_control
/// ages contacts by their stamps), so 10 s is far outside any clock offset the loop runs with,
/// and a replay (a bag of last week's poses) or a forged stamp (year 2100, or 0) falls outside it.
inline constexpr int64_t kMaxStampOffsetNs = 10'000'000'000LL;

/// False for a stamp farther than kMaxStampOffsetNs from `now_ns` (CLOCK_REALTIME).
inline bool stamp_plausible(int64_t stamp_ns, int64_t now_ns) {
  const int64_t d = stamp_ns - now_ns;
  return d < kMaxStampOffsetNs && d > -kMaxStampOffsetNs;
}

inline void set_time(builtin_interfaces::msg::dds_::Time_& t, int64_t ns) {
  t.sec(static_cast<int32_t>(ns / 1000000000));
  t.nanosec(static_cast<uint32_t>(ns % 1000000000));
}

}  // namespace palpate
