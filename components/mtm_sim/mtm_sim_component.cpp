// palpate::MtmSim — the simulated MTM (and, optionally, the operator's hand on it).
//
//   input   servo_jf     /MTMR/servo_jf      sensor_msgs/JointState  efforts (N·m)   (profile "command_reliable")
//   input   servo_jp     /MTMR/servo_jp      sensor_msgs/JointState  positions (rad), run by the dVRK's joint PD
//   output  measured_js  /MTMR/measured_js   sensor_msgs/JointState  q, q̇, applied effort  (profile "loop")
//   output  measured_cp  /MTMR/measured_cp   geometry_msgs/PoseStamped  X_MH, frame MTMR_base (profile "loop")
//   rate    rate_hz (default 1000 Hz) from the update thread; each update advances the plant
//           by one period (RK4 at step_s) with the latest command held (zero-order hold)
//   params  urdf, rate_hz [Hz], step_s [s], command_timeout_s [s], q_start [rad],
//           unmodeled_effects, scenario (operator YAML), trace_file (CSV of the handle)
//
// Watchdog: if no command newer than command_timeout_s arrived, the applied effort is zero
// (a real arm's power amplifiers would do the same); a servo_jp target is held until a newer
// command replaces it. Commands of the wrong size or with non-finite values are dropped and
// counted in the status' last_error.
#include <palpate/component.hpp>
#include <palpate/mtm_plant.hpp>
#include <palpate/msgs.hpp>
#include <palpate/pose_msgs.hpp>
#include <palpate/stamp.hpp>

#include <cstdio>
#include <memory>

namespace palpate {

class MtmSim : public Component {
 public:
  explicit MtmSim(const ComponentContext& c) : Component(c) {}

 protected:
  using JointState = sensor_msgs::msg::dds_::JointState_;
  using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;

  void on_configure() override {
    const std::string urdf = params().declare_string("urdf", std::string(PALPATE_SOURCE_DIR) + "/config/mtm.urdf",
                                                     "URDF of the arm");
    const std::string arm = params().declare_string("arm", "MTMR", "CRTK namespace of the arm (MTMR, MTML)");
    rate_hz_ = params().declare("rate_hz", 1000, "Hz", 50, 5000, "state publication and plant update rate");
    const double step_s = params().declare("step_s", 0.0005, "s", 1e-5, 0.01, "RK4 integration step");
    timeout_s_ = params().declare("command_timeout_s", 0.05, "s", 0.001, 10, "zero effort if commands stop for this long");
    const std::vector<double> q0 = params().declare_list("q_start", {0, 0, 0.2, 0, 0, 0, 0}, "rad", -10, 10, "initial joint positions");
    const bool unmodeled = params().declare_bool("unmodeled_effects", true, "wrist spring and cable residuals on");
    const std::string scenario = params().declare_string("scenario", "", "operator scenario YAML; empty: no hand");
    trace_file_ = params().declare_string("trace_file", "", "write t, handle position to this CSV at deactivate");
    const double trace_s = params().declare("trace_capacity_s", 60, "s", 1, 3600, "trace length kept");
    start_on_command_ = params().declare_bool("start_on_command", false,
                                              "hold the plant (and the scenario clock) until the first command");

    model_ = std::make_unique<robot::Model>(robot::Model::from_urdf_file(urdf, arm + "_base", arm + "_tool"));
    const int n = model_->dof();
    if (static_cast<int>(q0.size()) != n) throw ParameterError(context().name + ": q_start needs " + std::to_string(n) + " values");
    q_start_ = Eigen::Map<const Eigen::VectorXd>(q0.data(), n);
    sim::MtmPlantParams pp = sim::MtmPlantParams::defaults(n);
    pp.unmodeled_effects = unmodeled;
    pp.step_s = step_s;
    if (!scenario.empty()) {
      // A relative scenario path is relative to the repository (like the graph files' paths).
      const std::string file = scenario[0] == '/' ? scenario : std::string(PALPATE_SOURCE_DIR) + "/" + scenario;
      hand_ = std::make_unique<sim::OperatorHand>(sim::OperatorHand::from_yaml_file(file));
      pp.hand_mass = hand_->mass;
    }
    plant_ = std::make_unique<sim::MtmPlant>(*model_, pp);
    servo_ = sim::JointServo::dvrk_mtm();
    tau_ = Eigen::VectorXd::Zero(n);
    grip_ = Eigen::VectorXd::Zero(n);
    tau_total_ = Eigen::VectorXd::Zero(n);
    target_ = Eigen::VectorXd::Zero(n);
    if (!trace_file_.empty()) trace_.reserve(static_cast<size_t>(trace_s * rate_hz_) * 4);

    set_update_rate(rate_hz_);
    js_pub_ = make_publisher<JointState>("measured_js", "/" + arm + "/measured_js", "loop");
    cp_pub_ = make_publisher<PoseStamped>("measured_cp", "/" + arm + "/measured_cp", "loop");
    jf_sub_ = make_subscription<JointState>("servo_jf", "/" + arm + "/servo_jf", "command_reliable");
    jp_sub_ = make_subscription<JointState>("servo_jp", "/" + arm + "/servo_jp", "command_reliable");
    js_.header().frame_id(arm + "_base");
    js_.name(model_->joint_names());
    js_.position().assign(n, 0.0);
    js_.velocity().assign(n, 0.0);
    js_.effort().assign(n, 0.0);
    cp_.header().frame_id(arm + "_base");
  }

  void on_activate() override { plant_->reset(q_start_, Eigen::VectorXd::Zero(model_->dof())); }

  void update(double, double) override {
    // The newest valid command decides: efforts, or a position target for the joint PD.
    const dds::Latest<JointState> jf = jf_sub_->latest();
    const dds::Latest<JointState> jp = jp_sub_->latest();
    if (jf.fresh) accept(*jf.sample, jf.info, true);
    if (jp.fresh) accept(*jp.sample, jp.info, false);
    if (start_on_command_ && mode_ == Mode::none) {
      publish_state();
      return;
    }
    const bool timed_out = (dds::steady_ns() - command_steady_ns_) * 1e-9 > timeout_s_;
    if (mode_ == Mode::effort && !timed_out) {
      // tau_ holds the last accepted effort
    } else if (mode_ == Mode::position) {
      tau_ = servo_.torque(target_, plant_->q(), plant_->qd());
    } else {
      tau_.setZero();
    }
    Eigen::Vector3d F = Eigen::Vector3d::Zero();
    if (hand_) {
      const Eigen::Vector3d p = plant_->handle_pose().translation();
      F = hand_->force(plant_->time_s(), p, plant_->handle_velocity());
      hand_->grip(plant_->q(), plant_->qd(), q_start_, grip_);
      tau_total_ = tau_ + grip_;
    } else {
      tau_total_ = tau_;
    }
    plant_->advance(tau_total_, F, 1.0 / rate_hz_);
    publish_state();
  }

  void publish_state() {
    const int n = model_->dof();
    const int64_t now = dds::now_ns();
    set_time(js_.header().stamp(), now);
    for (int i = 0; i < n; ++i) {
      js_.position()[i] = plant_->q()(i);
      js_.velocity()[i] = plant_->qd()(i);
      js_.effort()[i] = tau_(i);
    }
    js_pub_->publish(js_);
    set_time(cp_.header().stamp(), now);
    const Eigen::Isometry3d& X_MH = plant_->handle_pose();
    to_msg(X_MH, cp_.pose());
    cp_pub_->publish(cp_);
    const bool running = !(start_on_command_ && mode_ == Mode::none);
    if (running && !trace_file_.empty() && trace_.size() + 4 <= trace_.capacity()) {
      trace_.push_back(plant_->time_s());
      trace_.push_back(X_MH.translation().x());
      trace_.push_back(X_MH.translation().y());
      trace_.push_back(X_MH.translation().z());
    }
  }

  void on_deactivate() override {
    if (trace_file_.empty()) return;
    std::FILE* f = std::fopen(trace_file_.c_str(), "w");
    if (!f) return;
    std::fprintf(f, "t_s,x_m,y_m,z_m\n");
    for (size_t i = 0; i + 3 < trace_.size(); i += 4)
      std::fprintf(f, "%.6f,%.9f,%.9f,%.9f\n", trace_[i], trace_[i + 1], trace_[i + 2], trace_[i + 3]);
    std::fclose(f);
  }

  void add_figures(ComponentFigures& f) override {
    if (rejected_ > 0) f.last_error = "rejected " + std::to_string(rejected_) + " malformed command(s)";
    if (plant_ && plant_->diverged_steps() > 0)
      f.last_error += (f.last_error.empty() ? "" : "; ") + std::to_string(plant_->diverged_steps()) +
                      " diverged integration step(s) undone";
  }

 private:
  enum class Mode { none, effort, position };

  void accept(const JointState& cmd, const dds::SampleInfo& info, bool effort) {
    const auto& v = effort ? cmd.effort() : cmd.position();
    const int n = model_->dof();
    if (static_cast<int>(v.size()) != n) {
      ++rejected_;
      return;
    }
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(v[i])) {
        ++rejected_;
        return;
      }
    for (int i = 0; i < n; ++i) (effort ? tau_ : target_)(i) = v[i];
    mode_ = effort ? Mode::effort : Mode::position;
    command_steady_ns_ = info.reception_steady_ns;
  }

  std::unique_ptr<robot::Model> model_;
  std::unique_ptr<sim::MtmPlant> plant_;
  std::unique_ptr<sim::OperatorHand> hand_;
  sim::JointServo servo_;
  Eigen::VectorXd q_start_, tau_, tau_total_, grip_, target_;
  double rate_hz_ = 1000, timeout_s_ = 0.05;
  bool start_on_command_ = false;
  Mode mode_ = Mode::none;
  int64_t command_steady_ns_ = 0;
  uint64_t rejected_ = 0;
  std::string trace_file_;
  std::vector<double> trace_;
  JointState js_;
  PoseStamped cp_;
  std::unique_ptr<dds::Publisher<JointState>> js_pub_;
  std::unique_ptr<dds::Publisher<PoseStamped>> cp_pub_;
  std::unique_ptr<dds::Subscription<JointState>> jf_sub_, jp_sub_;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::MtmSim, "palpate::MtmSim")
