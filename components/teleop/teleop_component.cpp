// palpate::Teleop — the MTM → PSM mapping of the dVRK, one PSM command per MTM pose.
//
//   input   mtm_cp   /MTMR/measured_cp     geometry_msgs/PoseStamped X_MH (profile "loop"), callback
//   input   psm_cp   /PSM1/measured_cp     geometry_msgs/PoseStamped X_ST (profile "loop"), latest value
//   input   clutch   /footpedals/clutch    sensor_msgs/Joy, buttons[0] = 1 pressed (profile "command_reliable")
//   output  servo_cp /PSM1/servo_cp        geometry_msgs/PoseStamped X_ST command (profile "command_reliable")
//   rate    event-driven: one command per MTM pose, on the receive thread; the command
//           carries the MTM sample's stamp
//   params  scale [-] (0.2), R_SM (row-major 3×3, MTM base in PSM base), follow_orientation
//
// Following starts when both poses are known and the clutch is released; pressing the
// clutch stops it (the PSM holds); releasing re-anchors at the current poses (no jump).
#include <palpate/component.hpp>
#include <palpate/msgs.hpp>
#include <palpate/pose_msgs.hpp>
#include <palpate/teleop.hpp>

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
    const auto R = params().declare_list("R_SM", {1, 0, 0, 0, 1, 0, 0, 0, 1}, "", -1, 1, "MTM base in PSM base, row-major");
    p.R_SM << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
    if ((p.R_SM * p.R_SM.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || p.R_SM.determinant() < 0)
      throw ParameterError(context().name + ": R_SM is not a rotation matrix");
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
    const bool pressed = clutch.sample && !clutch.sample->buttons().empty() && clutch.sample->buttons()[0] == 1;
    if (pressed) {
      teleop_->disengage();
      return;
    }
    if (!teleop_->following()) {
      const dds::Latest<PoseStamped> psm = psm_sub_->latest();
      if (!psm.sample || !from_msg(psm.sample->pose(), X_ST_)) return;  // wait for the PSM
      teleop_->engage(X_MH_, X_ST_);
    }
    cmd_.header().stamp() = m.header().stamp();
    to_msg(teleop_->command(X_MH_), cmd_.pose());  // X_ST command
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
