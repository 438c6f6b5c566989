#include <palpate/teleop/teleop.hpp>

namespace palpate::teleop {

void Teleop::engage(const Eigen::Isometry3d& X_MH, const Eigen::Isometry3d& X_ST) {
  p_MH0_ = X_MH.translation();
  p_ST0_ = X_ST.translation();
  R_offset_ = (p_.R_SM * X_MH.linear()).transpose() * X_ST.linear();
  X_ST_cmd_ = X_ST;
  following_ = true;
}

Step Teleop::step(const Eigen::Isometry3d& X_MH, bool clutch_pressed, const Eigen::Isometry3d* X_ST) {
  if (clutch_pressed) {
    disengage();
    return Step::clutched;
  }
  if (!following_) {
    if (X_ST == nullptr) return Step::waiting_for_psm;
    engage(X_MH, *X_ST);
  }
  command(X_MH);
  return Step::command;
}

const Eigen::Isometry3d& Teleop::command(const Eigen::Isometry3d& X_MH) {
  if (!following_) return X_ST_cmd_;
  X_ST_cmd_.translation() = p_ST0_ + p_.scale * (p_.R_SM * (X_MH.translation() - p_MH0_));
  if (p_.follow_orientation) X_ST_cmd_.linear() = p_.R_SM * X_MH.linear() * R_offset_;
  return X_ST_cmd_;
}

}  // namespace palpate::teleop
