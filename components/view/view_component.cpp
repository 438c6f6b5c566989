// palpate::View — the live view: a Foxglove WebSocket server (ws://127.0.0.1:8765 by default)
// bridging every topic of the domain, the view topics it makes from the loop (markers with
// the paper's force overlay, /tf), and a browser page at http://127.0.0.1:8765/.
//
// It runs in its own process at a low priority (the demo graph's `nice: 10`; the server
// thread is niced further): nothing it does is on the haptic loop. Inputs are
// latest-value subscriptions read at `rate_hz`; slow clients get the newest sample only (the
// server drops older ones per subscription), so a slow browser costs the view, not the loop.
//
// The page gets JSON on two channels of the same server: /palpate/view/state (contact,
// force, latency, statuses at rate_hz) and, through HTTP, /live/scene.json (written when the
// scene's revision changes; the state carries the revision so the page knows to fetch).
#include <palpate/framework/component.hpp>
#include <palpate/framework/log.hpp>
#include <palpate/view/foxglove_server.hpp>
#include <palpate/view/view_model.hpp>

#include "src/topic_bridge.hpp"

#include <filesystem>
#include <fstream>

namespace palpate {

namespace {
const char* kStateSchema = R"({"type":"object","description":"palpate view state: contact (scene frame S, m), force on the hand shown in S (N), loop latency (s), component statuses"})";

/// Writes `text` to dir/name through a temporary and a rename, so a reader never sees half.
/// False (the old file stays) if either step fails: a full disk or a cleaned /tmp must cost
/// the page its scene, not stop the view.
bool write_atomically(const std::filesystem::path& dir, const std::string& name, const std::string& text) {
  const auto tmp = dir / (name + ".tmp");
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    f.flush();
    if (!f) return false;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, dir / name, ec);
  return !ec;
}
}  // namespace

class View : public Component {
 public:
  explicit View(const ComponentContext& c) : Component(c) {}

 protected:
  void on_configure() override {
    view::ViewSettings s;
    s.psm = params().declare_string("psm", "PSM1", "PSM name: scene frame <psm>_base, tip <psm>_tip");
    s.mtm = params().declare_string("mtm", "MTMR", "MTM name: frames <mtm>_base, <mtm>_handle");
    s.R_SM = params().declare_rotation("R_SM", Eigen::Matrix3d::Identity(), "MTM base in PSM base (the teleop's)");
    s.p_WoM_W = params().declare_vector3("p_WoM_W", {0, 0.3, 0}, "m", -5, 5, "where the MTM base is drawn in the world");
    s.force_scale_m_per_N = params().declare("force_scale", 0.01, "m/N", 1e-5, 1, "force arrow length per newton");
    s.controller = params().declare_string("controller", "mtm_control", "instance whose status latency is the loop latency");
    model_ = std::make_unique<view::ViewModel>(s);
    options_.address = params().declare_string("address", "127.0.0.1", "address the server binds (127.0.0.1: this host only)");
    options_.port = params().declare_int("port", 8765, "", 0, 65535, "WebSocket and HTTP port (0: any free port)");
    options_.name = "palpate " + context().process;
    page_dir_ = params().declare_path("page_dir", "view", "the browser page's files");
    bridge_all_ = params().declare_bool("bridge", true, "advertise every topic of the domain to Foxglove clients");
    const double rate_hz = params().declare("rate_hz", 30.0, "Hz", 1, 200, "markers, /tf and page state");
    discovery_period_s_ = params().declare("discovery_period_s", 0.5, "s", 0.05, 10, "how often topics are looked for");
    set_update_rate(rate_hz);

    auto keep = CallbackKind::none;
    contact_ = make_subscription<view::ContactState>("contact", "/palpate/contact", "loop", {}, keep);
    wrench_ = make_subscription<view::WrenchStamped>("haptic_wrench", "/palpate/haptic_wrench", "loop", {}, keep);
    psm_cp_ = make_subscription<view::PoseStamped>("psm_cp", "/" + s.psm + "/measured_cp", "loop", {}, keep);
    mtm_cp_ = make_subscription<view::PoseStamped>("mtm_cp", "/" + s.mtm + "/measured_cp", "loop", {}, keep);
    // The scene is whole meshes (often over the 256 KiB a loop port takes): a port that may
    // hold large samples, not a loop port.
    scene_ = make_subscription<view::Scene>("scene", "/palpate/scene", "scene", {}, CallbackKind::may_allocate);
    status_ = make_subscription<view::ComponentStatus>(
        "status", "/palpate/status", "status",
        [this](const view::ComponentStatus& st, const dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(status_mutex_);
          statuses_.push_back(st);
        },
        CallbackKind::may_allocate);
    markers_pub_ = make_publisher<view::MarkerArray>("markers", "/palpate/view/markers", "status");
    scene_markers_pub_ = make_publisher<view::MarkerArray>("scene_markers", "/palpate/view/scene_markers", "scene");
    tf_pub_ = make_publisher<view::TFMessage>("tf", "/tf", "status");
  }

  void on_activate() override {
    char live_template[] = "/tmp/palpate_view_XXXXXX";
    if (!mkdtemp(live_template)) throw std::runtime_error("view: cannot make a directory for the live scene");
    live_dir_ = live_template;
    options_.http_mounts = {{"/live", live_dir_.string()},
                            {"/three", "/usr/share/javascript/three"},
                            {"/", page_dir_}};
    server_ = std::make_unique<view::FoxgloveServer>(options_);
    state_channel_ = server_->add_channel({"/palpate/view/state", "json", "palpate_view/State", kStateSchema, "jsonschema"});
    if (bridge_all_) bridge_ = std::make_unique<view::TopicBridge>(*context().participant, *server_);
    palpate::logger(context().name)->info("view: ws://{}:{} (Foxglove), http://{}:{}/ (browser)", options_.address,
                                         server_->port(), options_.address, server_->port());
    last_discovery_ns_ = 0;
    published_scene_revision_ = -1;
  }

  void update(double, double) override {
    const int64_t now_ns = dds::now_ns();
    if (auto c = contact_->latest(); c.fresh) model_->set_contact(*c.sample);
    if (auto w = wrench_->latest(); w.fresh) model_->set_haptic_wrench(*w.sample);
    if (auto p = psm_cp_->latest(); p.fresh) model_->set_psm_pose(*p.sample);
    if (auto p = mtm_cp_->latest(); p.fresh) model_->set_mtm_pose(*p.sample);
    if (auto sc = scene_->latest(); sc.fresh) {
      if (!model_->set_scene(*sc.sample)) ++rejected_scenes_;
    }
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      for (const auto& st : statuses_) model_->set_status(st);
      statuses_.clear();
    }
    if (model_->has_scene() && static_cast<int64_t>(model_->scene_revision()) != published_scene_revision_) {
      published_scene_revision_ = model_->scene_revision();
      model_->scene_markers(now_ns, markers_);
      scene_markers_pub_->publish(markers_);
      if (!write_atomically(live_dir_, "scene.json", model_->scene_json()))
        palpate::logger(context().name)->warn("view: cannot write {}/scene.json: the page keeps its old scene",
                                              live_dir_.string());
    }
    model_->contact_markers(now_ns, markers_);
    if (!markers_.markers().empty()) markers_pub_->publish(markers_);
    model_->transforms(now_ns, tf_);
    tf_pub_->publish(tf_);
    const std::string state = model_->state_json(now_ns);
    server_->publish(state_channel_, static_cast<uint64_t>(now_ns), reinterpret_cast<const uint8_t*>(state.data()),
                     state.size());
    if (bridge_) {
      const bool discover = now_ns - last_discovery_ns_ >= static_cast<int64_t>(discovery_period_s_ * 1e9);
      if (discover) last_discovery_ns_ = now_ns;
      bridge_->refresh(discover);
    }
  }

  void on_deactivate() override {
    bridge_.reset();
    server_.reset();
    std::error_code ec;
    if (!live_dir_.empty()) std::filesystem::remove_all(live_dir_, ec);
    live_dir_.clear();
  }

  void add_figures(ComponentFigures& f) override {
    if (rejected_scenes_) f.last_error = std::to_string(rejected_scenes_) + " malformed scenes ignored";
  }

 private:
  std::unique_ptr<view::ViewModel> model_;
  view::ServerOptions options_;
  std::string page_dir_;
  bool bridge_all_ = true;
  double discovery_period_s_ = 0.5;
  std::unique_ptr<dds::Subscription<view::ContactState>> contact_;
  std::unique_ptr<dds::Subscription<view::WrenchStamped>> wrench_;
  std::unique_ptr<dds::Subscription<view::PoseStamped>> psm_cp_, mtm_cp_;
  std::unique_ptr<dds::Subscription<view::Scene>> scene_;
  // Declared before the subscription whose callback fills them, so they outlive it.
  std::mutex status_mutex_;
  std::vector<view::ComponentStatus> statuses_;
  std::unique_ptr<dds::Subscription<view::ComponentStatus>> status_;
  std::unique_ptr<dds::Publisher<view::MarkerArray>> markers_pub_, scene_markers_pub_;
  std::unique_ptr<dds::Publisher<view::TFMessage>> tf_pub_;
  view::MarkerArray markers_;
  view::TFMessage tf_;
  std::unique_ptr<view::FoxgloveServer> server_;
  std::unique_ptr<view::TopicBridge> bridge_;
  uint32_t state_channel_ = 0;
  std::filesystem::path live_dir_;
  int64_t last_discovery_ns_ = 0;
  int64_t published_scene_revision_ = -1;
  uint64_t rejected_scenes_ = 0;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::View, "palpate::View")
