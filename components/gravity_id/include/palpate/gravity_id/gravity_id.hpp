// Gravity identification (paper eq. 10–12): G(q) = Υ(q)·Π is linear in the gravity
// parameters Π (per massive link: m, m·c in the link frame), so static holding torques T̄
// at K configurations give  [Υ(q_1); …; Υ(q_K)] Π_E ≈ [T̄_1; …; T̄_K]  and  Π_E = Υ⁺ T̄ (eq. 12).
//
// Not every column of the stacked regressor is identifiable (links that rotate about a
// vertical axis, moments along a joint axis, ...): a column-pivoting QR picks a base set of
// independent columns; the other parameters are set to zero, which leaves Υ(q)·Π_E — all the
// controller uses — unchanged.
//
// `calibrate` is the procedure: drive the arm (any ArmInterface: the simulated MTM in lock
// step, or a real one over DDS) to each configuration with servo_jp, wait until it is still,
// and average the efforts that hold it there.
#pragma once

#include <palpate/robot/robot_model.hpp>

#include <functional>
#include <string>
#include <vector>

namespace palpate::gravity_id {

struct Sample {
  Eigen::VectorXd q;    ///< measured joint positions (rad)
  Eigen::VectorXd tau;  ///< efforts holding the arm still there (N·m)
};

struct Fit {
  Eigen::VectorXd pi;                 ///< Π_E, full length (non-base entries 0)
  std::vector<int> base_columns;      ///< identifiable columns of Υ
  double condition_number = 0;        ///< of the base regressor
  Eigen::VectorXd fit_rms;            ///< per joint, on the fitting set (N·m)
  Eigen::VectorXd prediction_rms;     ///< per joint, on held-out configurations (N·m)
  Eigen::VectorXd prediction_max;     ///< per joint, on held-out configurations (N·m)
  size_t fit_samples = 0, held_out_samples = 0;
};

/// Least squares on the base columns. Throws std::invalid_argument on empty or mis-sized data.
Fit identify(const robot::Model& model, const std::vector<Sample>& fit_set,
             const std::vector<Sample>& held_out);

/// Predicted holding torque Υ(q)·Π at q.
Eigen::VectorXd predict(const robot::Model& model, robot::Data& data, const Eigen::VectorXd& pi,
                        const Eigen::VectorXd& q);

/// `count` configurations spread over the joint limits (shrunk by `margin` rad), seeded.
std::vector<Eigen::VectorXd> calibration_configurations(const robot::Model& model, size_t count,
                                                        unsigned seed, double margin = 0.1);

/// What the calibration needs from an arm.
struct ArmInterface {
  std::function<void(const Eigen::VectorXd& q)> servo_jp;
  /// Returns false when no new state arrived within its own timeout.
  std::function<bool(Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& effort)> measured_js;
  /// Lets time pass: a simulation step, or a sleep for a real arm.
  std::function<void(double seconds)> wait;
};

struct CalibrationOptions {
  double settle_timeout_s = 3.0;  ///< per configuration
  double still_velocity = 0.005;  ///< rad/s: "still" when every |q̇| is below this …
  double still_time_s = 0.3;      ///< … for this long
  double average_time_s = 0.2;    ///< then efforts are averaged over this window
  double sample_period_s = 0.001;
};

/// Drives the arm through `configurations`; configurations where it never came to rest are
/// skipped and counted in `skipped`.
std::vector<Sample> calibrate(ArmInterface& arm, const std::vector<Eigen::VectorXd>& configurations,
                              const CalibrationOptions& options, size_t* skipped = nullptr);

/// Writes Π_E and the fit report as YAML (what mtm_control reads). Throws on I/O errors.
void write_yaml(const std::string& path, const robot::Model& model, const Fit& fit,
                const std::string& provenance);
/// Reads Π_E back; throws std::runtime_error naming the file on a missing or mis-sized vector.
Eigen::VectorXd read_parameters(const std::string& path, const robot::Model& model);

}  // namespace palpate::gravity_id
