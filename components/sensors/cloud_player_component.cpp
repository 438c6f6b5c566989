// palpate::CloudPlayer — plays recorded point clouds (PCD or PLY, one file or a directory
// of them in name order) as sensor_msgs/PointCloud2, so perception and the haptic loop run
// on recorded data. Just another publisher of the sensor topic: swapping it for a camera
// (or back) is a change of launch file.
//
// Ports and parameters: `palpate_container --describe palpate::CloudPlayer` (printed from the
// declarations below). Each file keeps its own layout (fields, offsets, organized width ×
// height), stamped when published; by default the recording organ_breathing rendered at build
// time and installed under share/palpate/recordings.
//
// Every file is read and checked when the component is configured, so a bad recording is
// a configuration error naming the file, not a surprise mid-run.
#include <palpate/sensors/cloud_files.hpp>
#include <palpate/framework/component.hpp>
#include <palpate/msgs.hpp>
#include <palpate/framework/stamp.hpp>

namespace palpate {

class CloudPlayer : public Component {
 public:
  explicit CloudPlayer(const ComponentContext& c) : Component(c) {}

 protected:
  using PointCloud2 = sensor_msgs::msg::dds_::PointCloud2_;

  void on_configure() override {
    const std::string files = params().declare_path(
        "files", "recordings/organ_breathing", "a .pcd/.ply file or a directory of them");
    const double rate = params().declare("rate_hz", 10, "Hz", 0.1, 120, "clouds per second");
    loop_ = params().declare_bool("loop", true, "start again after the last file");
    const std::string frame = params().declare_string("frame_id", "camera", "the clouds' frame");
    if (files.empty()) throw ParameterError(context().name + ": files: no recording given");
    try {
      for (const std::string& f : sensors::list_cloud_files(files)) {
        const sensors::RecordedCloud r = sensors::load_cloud_file(f);
        PointCloud2 m;
        m.header().frame_id(frame);
        m.height(r.height);
        m.width(r.width);
        m.point_step(r.point_step);
        m.row_step(r.row_step);
        m.is_bigendian(false);
        m.is_dense(false);
        for (const auto& cf : r.fields) {
          sensor_msgs::msg::dds_::PointField_ pf;
          pf.name(cf.name);
          pf.offset(cf.offset);
          pf.datatype(cf.datatype);
          pf.count(cf.count);
          m.fields().push_back(pf);
        }
        m.data(r.data);
        clouds_.push_back(std::move(m));
      }
    } catch (const sensors::CloudFileError& e) {
      throw ParameterError(context().name + ": files: " + e.what());
    }
    pub_ = make_publisher<PointCloud2>("points", "/camera/depth/points", "sensor_data");
    set_update_rate(rate);
  }

  void update(double, double) override {
    if (next_ >= clouds_.size()) {
      if (!loop_) return;  // played once: stay quiet
      next_ = 0;
    }
    PointCloud2& m = clouds_[next_++];
    set_time(m.header().stamp(), dds::now_ns());
    pub_->publish(m);
    played_.fetch_add(1);
  }

  void add_figures(ComponentFigures& f) override {
    f.cycles = played_.load();
    if (!loop_ && played_.load() >= clouds_.size()) f.last_error = "played all " + std::to_string(clouds_.size()) + " cloud(s)";
  }

 private:
  std::vector<PointCloud2> clouds_;
  size_t next_ = 0;
  bool loop_ = true;
  std::atomic<uint64_t> played_{0};
  std::unique_ptr<dds::Publisher<PointCloud2>> pub_;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::CloudPlayer, "palpate::CloudPlayer")
