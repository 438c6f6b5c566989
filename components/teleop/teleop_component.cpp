// palpate::Teleop — the MTM → PSM mapping of the dVRK, one PSM command per MTM pose.
//
// Ports and parameters: `palpate_container --describe palpate::Teleop` (printed from the
// declarations below). Event-driven: one X_ST command per MTM pose X_MH, on the receive
// thread, carrying the MTM sample's stamp. The clutch/engage decision is teleop::Teleop::step.
//
// Restarts: the mapping is saved in the launcher's state directory at every engage and
// clutch (anchor_file.hpp); a restarted teleop (PALPATE_RESTART_COUNT > 0) resumes it
// instead of re-anchoring, absorbing the drift while the hand moves (teleop.hpp). A first
// start, or a start without a state directory, engages fresh. A PSM pose older than
// `psm_timeout_s`, or a gap that long in the MTM poses (this process was stopped), stops
// following; when both arms are back the same mapping resumes with the drift absorbed
// (a restarted PSM at home included). MTM poses farther than
// `max_reach` from the MTM base are not a hand on a handle: rejected, counted, no command.
// Hostile input (docs/hostile_input.md): an MTM pose stamped more than 10 s from this host's
// clock (rejected_stamp), or past max_input_rate_hz (rate_excess, a second writer), makes no
// command; a PSM pose that is not finite or not a unit quaternion is refused before it
// becomes the latest value (psm_rejected_malformed).
#include <palpate/framework/backlog_filter.hpp>
#include <palpate/framework/component.hpp>
#include <palpate/msgs.hpp>
#include <palpate/framework/pose_msgs.hpp>
#include <palpate/framework/rate_guard.hpp>
#include <palpate/framework/stamp.hpp>
#include <palpate/teleop/anchor_file.hpp>
#include <palpate/teleop/teleop.hpp>
#include <palpate/framework/log.hpp>

#include <memory>
#include <optional>

namespace palpate {

class TeleopComponent : public Component {
 public:
  explicit TeleopComponent(const ComponentContext& c) : Component(c) {}

 protected:
  using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
  using Joy = sensor_msgs::msg::dds_::Joy_;

  void on_configure() override {
    teleop::TeleopParams p;
    p.scale = params().declare("scale", 0.2, "", 0.01, 2, "PSM motion per MTM motion");
    p.R_SM = params().declare_rotation("R_SM", Eigen::Matrix3d::Identity(), "MTM base in PSM base");
    p.follow_orientation = params().declare_bool("follow_orientation", true, "the tool follows the handle's orientation");
    const std::string mtm = params().declare_string("mtm", "MTMR", "CRTK namespace of the master");
    const std::string psm = params().declare_string("psm", "PSM1", "CRTK namespace of the slave");
    p.absorb_ratio = params().declare("absorb_ratio", 1.0, "", 0.05, 1,
                                      "after a restart: resume offset absorbed per unit of commanded motion");
    max_reach_m_ = params().declare("max_reach", 1.0, "m", 0.1, 10, "MTM poses farther from the MTM base are rejected");
    psm_timeout_s_ = params().declare("psm_timeout_s", 0.1, "s", 0.005, 10,
                                      "stop following when the PSM's pose is older than this");
    const double max_rate_hz = params().declare(
        "max_input_rate_hz", 2000, "Hz", 10, 100000,
        "MTM poses acted on per second at most (bursts of 100 pass); the excess is dropped and counted");
    rate_guard_ = std::make_unique<RateGuard>(max_rate_hz, RateGuard::kLoopBurst);
    teleop_ = std::make_unique<teleop::Teleop>(p);
    if (!context().state_dir.empty()) {
      anchor_path_ = context().state_dir + "/" + context().name + ".anchor";
      anchor_tmp_path_ = anchor_path_ + ".tmp";
      if (context().restart_count > 0) {
        std::string error;
        saved_ = teleop::load_anchor(anchor_path_, &error);
        if (saved_)
          palpate::logger(context().name)->info("restarted ({}): resuming the saved mapping{}", context().restart_count,
                      saved_->following ? "" : " (it was clutched)");
        else
          palpate::logger(context().name)->warn("restarted ({}) without a usable saved mapping, engaging fresh: {}", context().restart_count, error);
      }
    }
    out_ = make_publisher<PoseStamped>("servo_cp", "/" + psm + "/servo_cp", "command_reliable");
    psm_sub_ = make_subscription<PoseStamped>("psm_cp", "/" + psm + "/measured_cp", "loop");
    psm_sub_->accept([this](const PoseStamped& m, const dds::SampleInfo&) {
      Eigen::Isometry3d X;
      if (from_msg(m.pose(), X)) return true;
      psm_rejected_malformed_.fetch_add(1, std::memory_order_relaxed);
      return false;
    });
    clutch_sub_ = make_subscription<Joy>("clutch", "/footpedals/clutch", "command_reliable");
    mtm_sub_ = make_subscription<PoseStamped>("mtm_cp", "/" + mtm + "/measured_cp", "loop",
                                              [this](const PoseStamped& m, const dds::SampleInfo& info) {
                                                // After this process was stopped, the queued poses
                                                // are a replay of the past: only the newest counts.
                                                if (backlog_.skip(info.source_timestamp_ns, info.reception_steady_ns)) {
                                                  skipped_backlog_.store(backlog_.skipped(), std::memory_order_relaxed);
                                                  return;
                                                }
                                                // Past the design rate (a second writer): no command.
                                                if (!rate_guard_->admit(info.reception_steady_ns)) {
                                                  rate_excess_.store(rate_guard_->excess(), std::memory_order_relaxed);
                                                  return;
                                                }
                                                on_mtm(m, info.reception_steady_ns);
                                              });
    cmd_.header().frame_id(psm + "_base");
  }

  void add_figures(ComponentFigures& f) override {
    f.cycles = commands_.load();
    f.count("rejected_malformed", rejected_malformed_.load(), "malformed MTM pose(s) rejected", reported_[0]);
    f.count("rejected_out_of_reach", rejected_out_of_reach_.load(), "MTM pose(s) beyond max_reach rejected", reported_[1]);
    f.count("rejected_stamp", rejected_stamp_.load(), "MTM pose(s) stamped more than 10 s from now rejected", reported_[2]);
    f.count("rate_excess", rate_excess_.load(), "MTM pose(s) beyond max_input_rate_hz dropped", reported_[3]);
    f.count("psm_rejected_malformed", psm_rejected_malformed_.load(), "malformed PSM pose(s) refused", reported_[4]);
    f.value("resume_offset_m", resume_offset_m_.load());
    f.value("psm_lost", psm_lost_.load());
    f.value("gaps", gaps_.load());
    f.value("skipped_backlog", skipped_backlog_.load());
    if (anchor_save_failures_.load()) f.value("anchor_save_failures", anchor_save_failures_.load());
  }

 private:
  void on_mtm(const PoseStamped& m, int64_t received_ns) {
    if (state() != LifecycleState::active) return;
    if (!from_msg(m.pose(), X_MH_)) {
      rejected_malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    if (X_MH_.translation().norm() > max_reach_m_) {
      rejected_out_of_reach_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    // The command carries this stamp down the loop: one from far away is not the hand now.
    if (!stamp_plausible(to_ns(m.header().stamp()), dds::now_ns())) {
      rejected_stamp_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    const dds::Latest<Joy> clutch = clutch_sub_->latest();
    const bool pressed = clutch.sample && teleop::pedal_pressed(clutch.sample->buttons());
    const dds::Latest<PoseStamped> psm = psm_sub_->latest();
    // A gap in the MTM poses as this process saw them: it was stopped (or the MTM was).
    const bool gap = last_mtm_ns_ > 0 && (received_ns - last_mtm_ns_) * 1e-9 > psm_timeout_s_;
    last_mtm_ns_ = received_ns;
    if (teleop_->following() && (gap || !psm.sample || psm.age_s() > psm_timeout_s_)) {
      // The PSM went silent (its process died, or the network), or this process was away:
      // stop following, as the dVRK's teleop does when an arm fails. When both are back the
      // same mapping resumes, absorbing the drift while the hand moves (the hand met no
      // resistance meanwhile; a fresh anchor would keep that offset for the next press).
      saved_ = teleop_->anchor();
      teleop_->disengage();
      (gap ? gaps_ : psm_lost_).fetch_add(1, std::memory_order_relaxed);
    }
    if (pressed) saved_.reset();  // a clutch asks for a new anchor
    const Eigen::Isometry3d* X_ST = nullptr;
    if (!pressed && !teleop_->following() && psm.sample && psm.age_s() <= psm_timeout_s_ &&
        from_msg(psm.sample->pose(), X_ST_))
      X_ST = &X_ST_;
    if (saved_ && X_ST && !pressed) {
      teleop_->resume(*saved_, X_MH_, *X_ST);  // the first engagement after a restart
      saved_.reset();
    }
    const teleop::Step step = teleop_->step(X_MH_, pressed, X_ST);
    if (teleop_->following() != saved_following_) save_anchor();
    resume_offset_m_.store(teleop_->resume_offset_S().norm(), std::memory_order_relaxed);
    if (step != teleop::Step::command) return;
    cmd_.header().stamp() = m.header().stamp();
    to_msg(teleop_->last_command(), cmd_.pose());  // X_ST command
    out_->publish(cmd_);
    commands_.fetch_add(1, std::memory_order_relaxed);
  }

  void save_anchor() {
    saved_following_ = teleop_->following();
    if (anchor_path_.empty()) return;
    if (!teleop::save_anchor(anchor_path_.c_str(), anchor_tmp_path_.c_str(), teleop_->anchor()))
      anchor_save_failures_.fetch_add(1, std::memory_order_relaxed);
  }

  std::unique_ptr<teleop::Teleop> teleop_;
  double max_reach_m_ = 1.0, psm_timeout_s_ = 0.1;
  std::string anchor_path_, anchor_tmp_path_;
  std::optional<teleop::Anchor> saved_;  ///< to resume after a restart, until engaged
  bool saved_following_ = false;         ///< what the anchor file says
  std::atomic<uint64_t> rejected_malformed_{0}, rejected_out_of_reach_{0}, anchor_save_failures_{0}, psm_lost_{0}, gaps_{0};
  int64_t last_mtm_ns_ = 0;  ///< reception (steady clock) of the last MTM pose acted on (callback thread)
  uint64_t reported_[5] = {};  ///< the counters at the last status (ComponentFigures::count)
  std::unique_ptr<RateGuard> rate_guard_;  ///< on the MTM pose callback's thread only
  std::atomic<uint64_t> rejected_stamp_{0}, rate_excess_{0}, psm_rejected_malformed_{0};
  std::atomic<double> resume_offset_m_{0};
  BacklogFilter backlog_;  ///< on the MTM pose callback's thread only
  std::atomic<uint64_t> skipped_backlog_{0};
  Eigen::Isometry3d X_MH_ = Eigen::Isometry3d::Identity(), X_ST_ = Eigen::Isometry3d::Identity();
  std::atomic<uint64_t> commands_{0};
  PoseStamped cmd_;
  std::unique_ptr<dds::Publisher<PoseStamped>> out_;
  std::unique_ptr<dds::Subscription<PoseStamped>> psm_sub_, mtm_sub_;
  std::unique_ptr<dds::Subscription<Joy>> clutch_sub_;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::TeleopComponent, "palpate::Teleop")
