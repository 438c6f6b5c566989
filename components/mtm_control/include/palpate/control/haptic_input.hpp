// From what the loop receives to what the stiffness controller takes: the newest contact
// and the arm sample's period. Plain values (the component copies the message fields), no DDS,
// no allocation.
#pragma once

#include <palpate/control/stiffness_controller.hpp>

#include <cstdint>

namespace palpate::control {

/// The ContactState fields the controller uses, in the PSM base frame S.
struct ContactReading {
  bool in_contact = false;
  Eigen::Vector3d deflection_S = Eigen::Vector3d::Zero();  ///< m, on the contact normal
  Eigen::Vector3d velocity_S = Eigen::Vector3d::Zero();    ///< m/s, on the contact normal
  int64_t stamp_ns = 0;  ///< the stamp of the measurement it was computed from (sender's clock)
  /// Seconds since this process received it, on its own monotonic clock. The stamp alone
  /// cannot be trusted across hosts: a stamp from a clock ahead of ours (or a forged one)
  /// would look fresh for as long as the sender is silent.
  double received_age_s = 0;
};

/// The age given to "no contact heard yet": older than any deadline (so the haptic force is
/// zero and the input counts as stale), and finite (so it is not counted as malformed).
inline constexpr double kNeverHeardAge_s = 1e9;

/// The controller's input at `now_ns` from the newest reading, or from none yet (nullptr).
/// Its age is the larger of the stamp's age and the time since it was received: a stamp
/// from the future (a remote clock ahead of ours) cannot keep a reading fresh once nothing
/// new arrives, and a reading that arrives late is as old as its stamp says.
HapticInput haptic_input(const ContactReading* newest, int64_t now_ns);

/// The period between two arm samples from their stamps; the nominal period for the first
/// sample, a repeated stamp or a jump of 0.1 s or more (a wild stamp must not scale damping).
double sample_period_s(int64_t stamp_ns, int64_t previous_stamp_ns, double nominal_s);

}  // namespace palpate::control
