// palpate::JointStateRelay — republishes joint states, keeping their stamps, and measures
// the age of each sample (now − header.stamp) on arrival.
//
// Ports: `palpate_container --describe palpate::JointStateRelay`. Event-driven: one output
// per input, on the receive thread.
#include <palpate/framework/component.hpp>
#include <palpate/framework/latency_window.hpp>
#include <palpate/msgs.hpp>
#include <palpate/framework/stamp.hpp>

namespace palpate {

class JointStateRelay : public Component {
 public:
  explicit JointStateRelay(const ComponentContext& c) : Component(c) {}

 protected:
  using JointState = sensor_msgs::msg::dds_::JointState_;

  void on_configure() override {
    out_ = make_publisher<JointState>("output", "/relay/MTMR/measured_js", "loop");
    in_ = make_subscription<JointState>("input", "/MTMR/measured_js", "loop",
                                        [this](const JointState& js, const dds::SampleInfo&) {
                                          if (state() != LifecycleState::active) return;
                                          const int64_t stamp_ns = to_ns(js.header().stamp());
                                          latency_.add((dds::now_ns() - stamp_ns) * 1e-9);
                                          out_->publish(js);
                                          relayed_.fetch_add(1, std::memory_order_relaxed);
                                        });
  }

  void add_figures(ComponentFigures& f) override {
    f.cycles = relayed_.load();
    latency_.summary(&f.latency_median_s, &f.latency_p99_s);
  }

 private:
  LatencyWindow latency_;
  std::atomic<uint64_t> relayed_{0};
  std::unique_ptr<dds::Publisher<JointState>> out_;
  std::unique_ptr<dds::Subscription<JointState>> in_;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::JointStateRelay, "palpate::JointStateRelay")
