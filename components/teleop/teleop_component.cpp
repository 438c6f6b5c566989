// palpate::Teleop — the MTM → PSM mapping of the dVRK, one PSM command per MTM pose.
//
// Ports and parameters: `palpate_container --describe palpate::Teleop` (printed from the
// declarations below). Event-driven: one X_ST command per MTM pose X_MH, on the receive
// thread, carrying the MTM sample's stamp. The clutch/engage decision is teleop::Teleop::step.
#include <palpate/framework/component.hpp>
#include <palpate/msgs.hpp>
#include <palpate/framework/pose_msgs.hpp>
#include <palpate/teleop/teleop.hpp>

#include <memory>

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
    teleop_ = std::make_unique<teleop::Teleop>(p);
    out_ = make_publisher<PoseStamped>("servo_cp", "/" + psm + "/servo_cp", "command_reliable");
    psm_sub_ = make_subscription<PoseStamped>("psm_cp", "/" + psm + "/measured_cp", "loop");
    clutch_sub_ = make_subscription<Joy>("clutch", "/footpedals/clutch", "command_reliable");
    mtm_sub_ = make_subscription<PoseStamped>("mtm_cp", "/" + mtm + "/measured_cp", "loop",
                                              [this](const PoseStamped& m, const dds::SampleInfo&) { on_mtm(m); });
    cmd_.header().frame_id(psm + "_base");
  }

  void add_figures(ComponentFigures& f) override {
    f.cycles = commands_.load();
    if (rejected_) f.last_error = "rejected " + std::to_string(rejected_) + " malformed pose(s)";
  }

 private:
  void on_mtm(const PoseStamped& m) {
    if (state() != LifecycleState::active) return;
    if (!from_msg(m.pose(), X_MH_)) {
      ++rejected_;
      return;
    }
    const dds::Latest<Joy> clutch = clutch_sub_->latest();
    const bool pressed = clutch.sample && teleop::pedal_pressed(clutch.sample->buttons());
    const Eigen::Isometry3d* X_ST = nullptr;
    if (!pressed && !teleop_->following()) {
      const dds::Latest<PoseStamped> psm = psm_sub_->latest();
      if (psm.sample && from_msg(psm.sample->pose(), X_ST_)) X_ST = &X_ST_;
    }
    if (teleop_->step(X_MH_, pressed, X_ST) != teleop::Step::command) return;
    cmd_.header().stamp() = m.header().stamp();
    to_msg(teleop_->last_command(), cmd_.pose());  // X_ST command
    out_->publish(cmd_);
    commands_.fetch_add(1, std::memory_order_relaxed);
  }

  std::unique_ptr<teleop::Teleop> teleop_;
  Eigen::Isometry3d X_MH_ = Eigen::Isometry3d::Identity(), X_ST_ = Eigen::Isometry3d::Identity();
  std::atomic<uint64_t> commands_{0};
  uint64_t rejected_ = 0;
  PoseStamped cmd_;
  std::unique_ptr<dds::Publisher<PoseStamped>> out_;
  std::unique_ptr<dds::Subscription<PoseStamped>> psm_sub_, mtm_sub_;
  std::unique_ptr<dds::Subscription<Joy>> clutch_sub_;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::TeleopComponent, "palpate::Teleop")
