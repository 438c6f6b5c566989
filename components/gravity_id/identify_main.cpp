// palpate_identify_gravity: run the calibration procedure and write the gravity parameters.
//
//   palpate_identify_gravity [--out FILE] [--arm MTMR|MTML] [--urdf FILE] [--configs N]
//                            [--held-out M] [--seed S] [--dds [--backend B] [--domain D]]
//
// Without --dds: against the simulated MTM in lock step (deterministic, fast).
// With --dds: against whatever publishes /<arm>/measured_js and accepts /<arm>/servo_jp —
// palpate's mtm_sim, or a real dVRK MTM — with the same procedure code.
#include <palpate/base/data_path.hpp>
#include <palpate/dds/participant.hpp>
#include <palpate/gravity_id/gravity_id.hpp>
#include <palpate/sim/mtm_plant.hpp>
#include <palpate/msgs.hpp>

#include <palpate/base/command_line.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <thread>

using namespace palpate;
using JointState = sensor_msgs::msg::dds_::JointState_;

int main(int argc, char** argv) {
  std::string out = "mtm_gravity.yaml", arm_name = "MTMR", backend, urdf;
  size_t configs = 36, held_out = 12;
  unsigned seed = 21;
  bool use_dds = false;
  int domain = -1;
  CLI::App app{"palpate_identify_gravity: run the gravity calibration and write the identified parameters"};
  app.option_defaults()->always_capture_default();
  app.add_option("--out", out, "parameter file to write (relative: the working directory)");
  app.add_option("--configs", configs, "calibration configurations")->check(CLI::PositiveNumber);
  app.add_option("--held-out", held_out, "held-out configurations for the report")->check(CLI::NonNegativeNumber);
  app.add_option("--seed", seed, "random seed of the configurations");
  app.add_flag("--dds", use_dds, "calibrate over DDS (mtm_sim or a real dVRK MTM) instead of lock-step");
  app.add_option("--arm", arm_name, "CRTK namespace of the arm (MTMR, MTML): its URDF's link prefix, and its topics with --dds");
  app.add_option("--urdf", urdf, "URDF of the arm (default: config/mtm.urdf for MTMR, config/mtml.urdf for MTML)");
  app.add_option("--backend", backend, "--dds: DDS vendor, fastdds | cyclonedds");
  app.add_option("--domain", domain, "--dds: DDS domain id (default: $PALPATE_DOMAIN_ID)")->check(CLI::Range(-1, 232));
  if (const auto status = palpate::parse_command_line(app, argc, argv)) return *status;
  try {
    if (urdf.empty()) urdf = palpate::data_dir() + (arm_name == "MTML" ? "/config/mtml.urdf" : "/config/mtm.urdf");
    const robot::Model model = robot::Model::from_urdf_file(urdf, arm_name + "_base", arm_name + "_tool");
    const int n = model.dof();
    gravity_id::ArmInterface arm;
    // Lock-step simulation.
    std::unique_ptr<sim::MtmPlant> plant;
    sim::JointServo servo = sim::JointServo::dvrk_mtm();
    Eigen::VectorXd target = Eigen::VectorXd::Zero(n);
    // DDS.
    std::shared_ptr<dds::Participant> participant;
    std::unique_ptr<dds::Publisher<JointState>> jp_pub;
    std::unique_ptr<dds::Subscription<JointState>> js_sub;
    JointState cmd;
    if (!use_dds) {
      plant = std::make_unique<sim::MtmPlant>(model, sim::MtmPlantParams::defaults(n));
      plant->reset(target, Eigen::VectorXd::Zero(n));
      arm.servo_jp = [&](const Eigen::VectorXd& q) { target = q; };
      arm.measured_js = [&](Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& e) {
        q = plant->q();
        qd = plant->qd();
        e = plant->effort();
        return true;
      };
      arm.wait = [&](double s) { plant->advance(servo.torque(target, plant->q(), plant->qd()), Eigen::Vector3d::Zero(), s); };
    } else {
      dds::ParticipantOptions o = dds::options_from_env();
      if (!backend.empty()) o.backend = dds::parse_backend(backend);
      if (domain >= 0) o.domain_id = domain;
      o.name = "palpate_identify_gravity";
      participant = dds::Participant::create(o);
      const dds::QosConfig qos = dds::QosConfig::load_file(palpate::data_dir() + "/config/qos.yaml");
      jp_pub = std::make_unique<dds::Publisher<JointState>>(*participant, "/" + arm_name + "/servo_jp", qos.profile("command_reliable"));
      js_sub = std::make_unique<dds::Subscription<JointState>>(*participant, "/" + arm_name + "/measured_js", qos.profile("loop"));
      cmd.name(model.joint_names());
      cmd.position().assign(n, 0.0);
      arm.servo_jp = [&](const Eigen::VectorXd& q) {
        for (int i = 0; i < n; ++i) cmd.position()[i] = q(i);
        jp_pub->publish(cmd);
      };
      arm.measured_js = [&](Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& e) {
        const auto l = js_sub->latest();
        if (!l.sample || l.age_s() > 0.1 || l.sample->position().size() != size_t(n) ||
            l.sample->velocity().size() != size_t(n) || l.sample->effort().size() != size_t(n))
          return false;
        q = Eigen::Map<const Eigen::VectorXd>(l.sample->position().data(), n);
        qd = Eigen::Map<const Eigen::VectorXd>(l.sample->velocity().data(), n);
        e = Eigen::Map<const Eigen::VectorXd>(l.sample->effort().data(), n);
        return true;
      };
      arm.wait = [&](double s) {
        jp_pub->publish(cmd);  // keep the command fresh for the arm's watchdog
        std::this_thread::sleep_for(std::chrono::duration<double>(s));
      };
      // Wait for the arm.
      Eigen::VectorXd q, qd, e;
      for (int k = 0; k < 200 && !arm.measured_js(q, qd, e); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (!arm.measured_js(q, qd, e)) throw std::runtime_error("no /" + arm_name + "/measured_js within 10 s");
    }
    gravity_id::CalibrationOptions opts;
    if (use_dds) opts.sample_period_s = 0.002;
    size_t skipped = 0;
    const auto fit_set = gravity_id::calibrate(arm, gravity_id::calibration_configurations(model, configs, seed, 0.15), opts, &skipped);
    const auto held = gravity_id::calibrate(arm, gravity_id::calibration_configurations(model, held_out, seed + 1, 0.15), opts, nullptr);
    const gravity_id::Fit fit = gravity_id::identify(model, fit_set, held);
    gravity_id::write_yaml(out, model, fit,
                           std::string("palpate_identify_gravity ") + (use_dds ? "over DDS" : "lock-step on the simulated MTM"));
    std::printf("%zu configurations (%zu did not settle), %zu held out, %zu base parameters, condition number %.3g\n",
                fit.fit_samples, skipped, fit.held_out_samples, fit.base_columns.size(), fit.condition_number);
    std::printf("fit rms per joint [N·m]:            ");
    for (int i = 0; i < n; ++i) std::printf(" %.4f", fit.fit_rms(i));
    std::printf("\nheld-out prediction rms [N·m]:      ");
    for (int i = 0; i < n; ++i) std::printf(" %.4f", fit.prediction_rms(i));
    std::printf("\nheld-out prediction max [N·m]:      ");
    for (int i = 0; i < n; ++i) std::printf(" %.4f", fit.prediction_max(i));
    std::printf("\nwrote %s\n", out.c_str());
  } catch (const std::exception& e) {
    std::cerr << "palpate_identify_gravity: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
