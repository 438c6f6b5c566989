// palpate::DepthCameraSim — a simulated depth camera watching the scene: ray casts the
// scene meshes (Embree) into an organized sensor_msgs/PointCloud2, so perception runs on
// realistic data with no hardware. Just a publisher of PointCloud2: any real driver that
// publishes the same topic replaces it.
//
// Ports and parameters: `palpate_container --describe palpate::DepthCameraSim` (printed from
// the declarations below). Organized width × height, fields x, y, z FLOAT32 (point_step 12) in
// the camera frame (x right, y down, z forward), NaN where there is no return.
#include <palpate/base/data_path.hpp>
#include <palpate/framework/component.hpp>
#include <palpate/sensors/depth_camera.hpp>
#include <palpate/msgs.hpp>
#include <palpate/perception/point_cloud.hpp>
#include <palpate/geometry/scene_io.hpp>
#include <palpate/framework/stamp.hpp>

#include <cstring>

namespace palpate {

class DepthCameraSim : public Component {
 public:
  explicit DepthCameraSim(const ComponentContext& c) : Component(c) {}

 protected:
  using PointCloud2 = sensor_msgs::msg::dds_::PointCloud2_;

  void on_configure() override {
    const std::string scene = params().declare_path("scene", "config/scenes/default.yaml", "scene file the camera sees");
    const double rate = params().declare("rate_hz", 30, "Hz", 0.5, 120, "frame rate");
    sensors::CameraModel m;
    m.width = params().declare_int("width", 640, "px", 8, 4096, "image width");
    m.height = params().declare_int("height", 480, "px", 8, 4096, "image height");
    m.fx = params().declare("fx", 525, "px", 1, 1e5, "focal length x");
    m.fy = params().declare("fy", 525, "px", 1, 1e5, "focal length y");
    m.cx = params().declare("cx", (m.width - 1) / 2.0, "px", -1e4, 1e4, "principal point x");
    m.cy = params().declare("cy", (m.height - 1) / 2.0, "px", -1e4, 1e4, "principal point y");
    m.noise = params().declare_bool("noise", true, "depth noise and dropouts");
    m.sigma0_m = params().declare("sigma0_m", 0.0005, "m", 0, 0.1, "depth noise at zero range");
    m.sigma2_per_m = params().declare("sigma2_per_m", 0.0015, "1/m", 0, 1, "depth noise growth with range²");
    m.cos_grazing = params().declare("cos_grazing", 0.17, "", 0, 1, "no return below this cos of the incidence angle");
    m.dropout = params().declare("dropout", 0.002, "", 0, 1, "random dropout fraction");
    const int seed = params().declare_int("seed", 1, "", 0, 1 << 30, "noise seed");
    const Eigen::Vector3d p_SoC_S = params().declare_vector3("xyz", {0, 0, -0.02}, "m", -10, 10, "camera position in the scene frame S");
    const Eigen::Vector3d rpy_SC = params().declare_vector3("rpy", {M_PI, 0, 0}, "rad", -7, 7, "camera orientation (default: looking down −z)");
    const std::string frame = params().declare_string("frame_id", "camera", "the cloud's frame");
    X_SC_ = geometry::pose_from_xyz_rpy(p_SoC_S, rpy_SC);
    try {
      const auto parts = geometry::load_scene_file(scene, data_dir());
      camera_ = std::make_unique<sensors::DepthCamera>(geometry::merge(parts), m, static_cast<uint32_t>(seed));
    } catch (const std::exception& e) {
      throw ParameterError(context().name + ": scene: " + e.what());
    }
    pub_ = make_publisher<PointCloud2>("points", "/camera/depth/points", "sensor_data");
    msg_.header().frame_id(frame);
    perception::set_float32_layout(msg_, {"x", "y", "z"}, m.width, m.height);
    set_update_rate(rate);
  }

  void update(double, double) override {
    const int64_t t_ns = dds::now_ns();
    valid_ = camera_->render(X_SC_, xyz_);
    std::memcpy(msg_.data().data(), xyz_.data(), xyz_.size() * sizeof(float));
    set_time(msg_.header().stamp(), t_ns);  // the moment the frame was taken
    pub_->publish(msg_);
    render_s_ = (dds::now_ns() - t_ns) * 1e-9;
  }

  void add_figures(ComponentFigures& f) override {
    f.last_error = "last frame: " + std::to_string(valid_.load()) + " points, " + std::to_string(render_s_.load() * 1e3) + " ms";
  }

 private:
  std::unique_ptr<sensors::DepthCamera> camera_;
  Eigen::Isometry3d X_SC_ = Eigen::Isometry3d::Identity();
  std::vector<float> xyz_;
  PointCloud2 msg_;
  std::atomic<size_t> valid_{0};
  std::atomic<double> render_s_{0};
  std::unique_ptr<dds::Publisher<PointCloud2>> pub_;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::DepthCameraSim, "palpate::DepthCameraSim")
