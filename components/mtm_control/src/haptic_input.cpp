#include <palpate/control/haptic_input.hpp>

#include <algorithm>

namespace palpate::control {

HapticInput haptic_input(const ContactReading* newest, int64_t now_ns) {
  HapticInput in;
  if (newest == nullptr) {
    in.age_s = kNeverHeardAge_s;
    return in;
  }
  in.in_contact = newest->in_contact;
  in.deflection_S = newest->deflection_S;
  in.velocity_S = newest->velocity_S;
  in.age_s = std::max((now_ns - newest->stamp_ns) * 1e-9, newest->received_age_s);
  return in;
}

double sample_period_s(int64_t stamp_ns, int64_t previous_stamp_ns, double nominal_s) {
  if (previous_stamp_ns <= 0) return nominal_s;
  const double dt = (stamp_ns - previous_stamp_ns) * 1e-9;
  return dt > 0 && dt < 0.1 ? dt : nominal_s;
}

}  // namespace palpate::control
