// palpate::JointStateSource — a simulated arm's joint-state stream, for trying a graph.
//
// Ports and parameters: `palpate_container --describe palpate::JointStateSource`. rate_hz
// (default 1000 Hz), from the update thread.
//
// Joint i follows q_i(t) = amplitude · sin(2π · frequency · t + i); velocity is its
// derivative. The stamp is the time of the sample, so downstream latency is measurable.
#include <palpate/framework/component.hpp>
#include <palpate/msgs.hpp>
#include <palpate/framework/stamp.hpp>

#include <cmath>

namespace palpate {

class JointStateSource : public Component {
 public:
  explicit JointStateSource(const ComponentContext& c) : Component(c) {}

 protected:
  void on_configure() override {
    const double rate_hz = params().declare("rate_hz", 1000, "Hz", 1, 10000, "publication rate");
    const int joints = params().declare_int("joints", 7, "", 1, 64, "number of joints");
    amplitude_ = params().declare("amplitude", 0.5, "rad", 0, 3.2, "joint motion amplitude");
    frequency_ = params().declare("frequency", 0.2, "Hz", 0, 100, "joint motion frequency");
    const std::string frame = params().declare_string("frame_id", "MTMR_base", "header frame_id");
    set_update_rate(rate_hz);
    out_ = make_publisher<sensor_msgs::msg::dds_::JointState_>("joint_states", "/MTMR/measured_js", "loop");
    // Preallocate the sample: update() only overwrites numbers.
    msg_.header().frame_id(frame);
    msg_.name().resize(joints);
    for (int i = 0; i < joints; ++i) msg_.name()[i] = "joint_" + std::to_string(i + 1);
    msg_.position().assign(joints, 0.0);
    msg_.velocity().assign(joints, 0.0);
    msg_.effort().assign(joints, 0.0);
  }

  void update(double t_s, double) override {
    const int64_t now = dds::now_ns();
    set_time(msg_.header().stamp(), now);
    const double w = 2 * M_PI * frequency_;
    for (size_t i = 0; i < msg_.position().size(); ++i) {
      msg_.position()[i] = amplitude_ * std::sin(w * t_s + double(i));
      msg_.velocity()[i] = amplitude_ * w * std::cos(w * t_s + double(i));
    }
    out_->publish(msg_);
  }

 private:
  double amplitude_ = 0, frequency_ = 0;
  sensor_msgs::msg::dds_::JointState_ msg_;
  std::unique_ptr<dds::Publisher<sensor_msgs::msg::dds_::JointState_>> out_;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::JointStateSource, "palpate::JointStateSource")
