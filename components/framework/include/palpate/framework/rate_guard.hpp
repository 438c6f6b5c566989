// RateGuard: keeps an event-driven loop component (one output per input sample: mtm_control,
// teleop, collision) from being driven harder than its design rate by an extra writer on its
// input topic. A token bucket: `rate_hz` samples per second on average, bursts of `burst`
// passing (the vendor hands over a few samples back to back after a scheduling hiccup, and
// those must not be lost). A second writer's well-formed samples cannot be told from the
// arm's by their content; what this guarantees is that the component's work and its output
// rate stay bounded whatever arrives, and that the excess is counted. Plain integers: no
// DDS, no allocation, no lock.
#pragma once

#include <algorithm>
#include <cstdint>

namespace palpate {

class RateGuard {
 public:
  /// The burst the loop components allow: 100 samples, 0.1 s of the 1 kHz loop. A sim or a
  /// vendor catching up after a stall hands over tens of fresh samples back to back (at 20,
  /// the closed loop across three hosts lost 1-40 good samples a second, clean); a stall
  /// longer than this is a fault the stale-input fade and BacklogFilter handle.
  static constexpr double kLoopBurst = 100;

  RateGuard(double rate_hz, double burst) : rate_per_ns_(rate_hz * 1e-9), burst_(burst), tokens_(burst) {}

  /// True: act on the sample received at `reception_ns` (monotonic); false: over the rate,
  /// counted in excess().
  bool admit(int64_t reception_ns) {
    if (last_ns_ != 0 && reception_ns > last_ns_)
      tokens_ = std::min(burst_, tokens_ + static_cast<double>(reception_ns - last_ns_) * rate_per_ns_);
    last_ns_ = std::max(last_ns_, reception_ns);
    if (tokens_ >= 1.0) {
      tokens_ -= 1.0;
      return true;
    }
    ++excess_;
    return false;
  }
  uint64_t excess() const { return excess_; }

 private:
  double rate_per_ns_, burst_, tokens_;
  int64_t last_ns_ = 0;
  uint64_t excess_ = 0;
};

}  // namespace palpate
