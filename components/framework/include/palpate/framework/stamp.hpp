// Message stamps (builtin_interfaces/Time) ↔ nanoseconds on CLOCK_REALTIME (dds::now_ns()).
#pragma once

#include <palpate/msgs.hpp>

#include <cstdint>

namespace palpate {

inline int64_t to_ns(const builtin_interfaces::msg::dds_::Time_& t) {
  return static_cast<int64_t>(t.sec()) * 1000000000LL + t.nanosec();
}

inline void set_time(builtin_interfaces::msg::dds_::Time_& t, int64_t ns) {
  t.sec(static_cast<int32_t>(ns / 1000000000));
  t.nanosec(static_cast<uint32_t>(ns % 1000000000));
}

}  // namespace palpate
