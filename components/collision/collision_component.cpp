// palpate::Collision — the SPR at the PSM tool tip against the scene, one ContactState per
// PSM pose (paper section 3, Algorithm 1).
//
//   input   psm_cp      /PSM1/measured_cp     geometry_msgs/PoseStamped X_ST (profile "loop"), callback
//   input   psm_cv      /PSM1/measured_cv     geometry_msgs/TwistStamped (profile "loop"), latest value
//   input   scene_mesh  /palpate/scene_mesh   palpate_msgs/SceneMesh (profile "scene"), callback:
//                       adds or replaces the mesh with that id (an empty mesh removes it)
//   output  contact     /palpate/contact      palpate_msgs/ContactState (profile "loop"), stamp =
//                       the PSM pose's stamp, frame PSM1_base
//   output  scene       /palpate/scene        palpate_msgs/SceneMesh (profile "scene"): every part
//                       of the scene as loaded, for monitors and recorders
//   rate    event-driven: one query per PSM pose, on the component's query thread, always on
//           the newest pose (a slow query never builds a backlog of stale poses)
//   params  scene (file, relative to the repository; "" = meshes from topics only), radius [m],
//           strategy, force_shading, friction [-], crease_deg [deg], max_contacts,
//           publish_contacts, psm
//
// Threads: the pose callback only wakes the query thread (a semaphore post); that thread is
// the loop path — it takes the newest pose, queries the current scene and publishes, without
// allocating or locking. New meshes arrive on another callback, which only copies
// them to the builder thread; the builder validates, builds the BVH and the query buffers,
// and hands the finished scene over through an atomic pointer. The loop takes it after
// publishing a contact, warms it in the slack before the next pose (one query at the current
// pose: the first query on a new mesh is mostly cache misses and the proxy re-settling on the
// moved surface, ~0.1–0.2 ms, which would otherwise land on a contact's latency), swaps it
// in at that next pose (the proxy carries over) and hands the old one back for the builder
// to free.
// A mesh that only moved (same triangles, e.g. a sensed surface breathing) is refitted —
// the previous model's adjacency and a copy of its BVH with new extents — not rebuilt.
// Meshes arriving faster than the builder keeps up replace their pending predecessor of the
// same id (the newest counts), and /palpate/scene is re-announced at most once a second.
#include <palpate/component.hpp>
#include <palpate/msgs.hpp>
#include <palpate/pose_msgs.hpp>
#include <palpate/scene_io.hpp>
#include <palpate/spr_collision.hpp>
#include <palpate/stamp.hpp>
#include <palpate/latency_window.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include <malloc.h>
#include <semaphore.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace palpate {

class CollisionComponent : public Component {
 public:
  explicit CollisionComponent(const ComponentContext& c) : Component(c) { sem_init(&wake_query_, 0, 0); }
  ~CollisionComponent() override {
    stop_query_.store(true);  // the query thread reads pose_sub_: stop it first
    sem_post(&wake_query_);
    if (query_thread_.joinable()) query_thread_.join();
    pose_sub_.reset();  // no callback may run into what follows
    mesh_sub_.reset();
    sem_destroy(&wake_query_);
    stop_builder();
    delete current_;
    delete staged_;
    delete ready_.exchange(nullptr);
    delete retired_.exchange(nullptr);
  }

 protected:
  using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
  using TwistStamped = geometry_msgs::msg::dds_::TwistStamped_;
  using ContactState = palpate_msgs::msg::dds_::ContactState_;
  using SceneMesh = palpate_msgs::msg::dds_::SceneMesh_;

  struct Scene {
    std::unique_ptr<collision::SceneModel> model;
    std::unique_ptr<collision::SprQuery> query;
    size_t triangles = 0;
    int64_t stamp_ns = 0;  // newest stamp among the topic meshes it holds (0: none)
  };

  void on_configure() override {
    // Scene builds allocate and free tens of MB per sensed mesh. glibc hands blocks that
    // big back to the kernel at once (mmap/munmap), and every next build faults them in
    // again: 22 of 26 ms of a 16k-triangle refit on this VM (palpate_sensing_bench).
    // Keep them in the heap instead (process-wide; memory stays reserved for reuse).
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    const std::string scene = params().declare_string(
        "scene", "config/scenes/default.yaml", "scene file placing meshes in the PSM base frame (\"\" = none)");
    options_.radius = params().declare("radius", 0.015, "m", 0.001, 0.1, "SPR radius (paper: 15 mm)");
    options_.strategy = collision::parse_strategy(params().declare_string(
        "strategy", "proxy", "contact strategy", {"paper_average", "paper_plane", "nearest", "proxy"}));
    options_.force_shading = params().declare_bool("force_shading", true, "proxy: interpolated normals on smooth parts");
    options_.friction = params().declare("friction", 0.0, "", 0, 2, "proxy: Coulomb friction coefficient");
    crease_deg_ = params().declare("crease_deg", 30, "deg", 0, 180, "faces meeting at more than this are a sharp edge");
    options_.max_contacts = params().declare_int("max_contacts", 16384, "", 1, 1 << 20, "FCL contacts kept per query");
    const int publish = params().declare_int("publish_contacts", 16, "", 0, 1024, "raw contacts copied into ContactState");
    psm_ = params().declare_string("psm", "PSM1", "CRTK namespace of the slave arm");

    contact_pub_ = make_publisher<ContactState>("contact", "/palpate/contact", "loop");
    scene_pub_ = make_publisher<SceneMesh>("scene", "/palpate/scene", "scene");
    cv_sub_ = make_subscription<TwistStamped>("psm_cv", "/" + psm_ + "/measured_cv", "loop");

    msg_.header().frame_id(psm_ + "_base");
    msg_.strategy(collision::to_string(options_.strategy));
    msg_.spr_radius(options_.radius);
    msg_.contacts().reserve(publish);
    publish_contacts_ = static_cast<size_t>(publish);

    if (!scene.empty()) {
      const std::string root = PALPATE_SOURCE_DIR;
      try {
        parts_ = collision::load_scene_file(scene[0] == '/' ? scene : root + "/" + scene, root);
      } catch (const collision::MeshError& e) {
        throw ParameterError(context().name + ": scene: " + e.what());
      }
      current_ = build(parts_).release();
      last_built_ = current_;
    }
    builder_ = std::thread([this] { run_builder(); });
    mesh_sub_ = make_subscription<SceneMesh>("scene_mesh", "/palpate/scene_mesh", "scene",
                                             [this](const SceneMesh& m, const dds::SampleInfo&) { on_mesh(m); });
    pose_sub_ = make_subscription<PoseStamped>("psm_cp", "/" + psm_ + "/measured_cp", "loop",
                                               [this](const PoseStamped&, const dds::SampleInfo&) {
                                                 sem_post(&wake_query_);
                                               });
    // Only now: the query thread reads pose_sub_, and a pose may arrive (and post) while
    // make_subscription is still running (found as a start-up SIGSEGV in the loop test).
    query_thread_ = std::thread([this] { run_queries(); });
  }

  void on_activate() override {
    if (current_ && current_->query) current_->query->reset();
    std::lock_guard<std::mutex> lock(mutex_);
    announce_ = true;  // the builder owns parts_
    wake_.notify_one();
  }

  void add_figures(ComponentFigures& f) override {
    f.cycles = queries_.load();
    latency_.summary(&f.latency_median_s, &f.latency_p99_s);
    std::lock_guard<std::mutex> lock(mutex_);
    std::string e = scene_error_;
    if (builds_ + refits_ > 1) {  // live meshes: how they are taken in
      char b[200];
      double age_med = 0, age_p99 = 0;
      swap_age_.summary(&age_med, &age_p99);
      std::snprintf(b, sizeof b, "scene: %llu builds, %llu refits, last %.1f ms; mesh stamp → in the loop median %.1f ms, p99 %.1f ms",
                    static_cast<unsigned long long>(builds_), static_cast<unsigned long long>(refits_), last_build_s_ * 1e3,
                    age_med * 1e3, age_p99 * 1e3);
      e += (e.empty() ? "" : "; ") + std::string(b);
    }
    if (rejected_) e += (e.empty() ? "" : "; ") + std::string("rejected ") + std::to_string(rejected_) + " malformed pose(s)";
    if (truncated_) e += (e.empty() ? "" : "; ") + std::to_string(truncated_) + " truncated contact list(s)";
    f.last_error = e;
  }

 private:
  std::unique_ptr<Scene> build(const std::vector<collision::ScenePart>& parts) {
    const auto t0 = std::chrono::steady_clock::now();
    auto s = std::make_unique<Scene>();
    collision::TriangleMesh merged = collision::merge(parts);
    // The builder frees a scene only after the loop retired it, and the newest built one is
    // never retired: last_built_ is alive here (and only read, as the loop does).
    const collision::SceneModel* previous = last_built_ ? last_built_->model.get() : nullptr;
    bool refit = false;
    if (previous && previous->same_topology(merged)) {
      try {
        s->model = std::make_unique<collision::SceneModel>(*previous, merged.vertices);
        refit = true;
      } catch (const collision::MeshError&) {  // a triangle collapsed: build it anew
      }
    }
    if (!s->model) s->model = std::make_unique<collision::SceneModel>(std::move(merged), crease_deg_);
    s->query = std::make_unique<collision::SprQuery>(*s->model, options_);
    s->triangles = s->model->mesh().triangles.size();
    if (s->model->report().degenerate_removed)
      note_error("removed " + std::to_string(s->model->report().degenerate_removed) + " degenerate triangle(s)");
    for (const auto& [id, stamp] : stamps_) s->stamp_ns = std::max(s->stamp_ns, stamp);
    std::lock_guard<std::mutex> lock(mutex_);
    (refit ? refits_ : builds_) += 1;
    last_build_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  }

  void note_error(const std::string& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    scene_error_ = e;
  }

  // ---- loop path: one query per PSM pose, no allocation, no lock -----------------------
  void run_queries() {
    while (!stop_query_.load()) {
      sem_wait(&wake_query_);
      while (sem_trywait(&wake_query_) == 0) {  // several poses arrived: only the newest counts
      }
      if (stop_query_.load()) break;
      const dds::Latest<PoseStamped> l = pose_sub_->latest();
      if (l.fresh) on_pose(*l.sample);
    }
  }

  void on_pose(const PoseStamped& m) {
    if (state() != LifecycleState::active) return;
    take_new_scene();
    const Eigen::Vector3d p_SoT_S = get_xyz(m.pose().position());
    if (!p_SoT_S.allFinite()) {
      ++rejected_;
      return;
    }
    // The tip's velocity: the PSM's measured_cv if it is recent (and finite), else none.
    Eigen::Vector3d v_T_S = Eigen::Vector3d::Zero();
    const dds::Latest<TwistStamped> cv = cv_sub_->latest();
    if (cv.sample && cv.age_s() < 0.02) {
      v_T_S = get_xyz(cv.sample->twist().linear());
      if (!v_T_S.allFinite()) v_T_S.setZero();
    }
    msg_.header().stamp() = m.header().stamp();
    set_xyz(msg_.tool_tip(), p_SoT_S);
    if (!current_ || !current_->query) {
      clear_contact(p_SoT_S);
    } else {
      const collision::ContactResult& r = current_->query->query(p_SoT_S, v_T_S);
      if (r.truncated) ++truncated_;
      msg_.in_contact(r.in_contact);
      set_xyz(msg_.proxy(), r.proxy);
      set_xyz(msg_.normal(), r.normal);
      set_xyz(msg_.deflection(), r.deflection);
      set_xyz(msg_.velocity(), r.velocity);
      msg_.penetration_depth(r.depth);
      const auto& raw = current_->query->contacts();
      const size_t n = std::min(raw.size(), publish_contacts_);
      msg_.contacts().resize(n);  // within the reserved capacity
      for (size_t i = 0; i < n; ++i) {
        auto& c = msg_.contacts()[i];
        set_xyz(c.position(), raw[i].position);
        set_xyz(c.normal(), raw[i].normal);
        c.depth(std::max(0.0, raw[i].depth));
        c.mesh_index(static_cast<uint32_t>(raw[i].part));
        c.triangle_id(raw[i].triangle);
      }
      msg_.contacts_total(static_cast<uint32_t>(raw.size()));
    }
    contact_pub_->publish(msg_);
    latency_.add((dds::now_ns() - to_ns(m.header().stamp())) * 1e-9);
    queries_.fetch_add(1, std::memory_order_relaxed);
    stage_new_scene(p_SoT_S, v_T_S);  // after the contact is out: off its latency
  }

  // A ready scene is taken (owned by the loop from then on) and warmed by one query at the
  // current pose, its result unused; take_new_scene swaps it in at the next pose.
  void stage_new_scene(const Eigen::Vector3d& p_SoT_S, const Eigen::Vector3d& v_T_S) {
    if (staged_ || retired_.load(std::memory_order_acquire) != nullptr) return;  // builder not done freeing
    staged_ = ready_.exchange(nullptr, std::memory_order_acq_rel);
    if (!staged_ || !staged_->query) return;
    if (current_ && current_->query) staged_->query->continue_from(*current_->query);
    staged_->query->query(p_SoT_S, v_T_S);
  }

  void take_new_scene() {
    Scene* next = staged_;
    if (!next) return;
    staged_ = nullptr;
    if (current_ && current_->query && next->query) next->query->continue_from(*current_->query);
    retired_.store(current_, std::memory_order_release);  // (stage_new_scene saw it empty)
    current_ = next;
    if (next->stamp_ns) swap_age_.add((dds::now_ns() - next->stamp_ns) * 1e-9);
  }

  void clear_contact(const Eigen::Vector3d& p) {
    msg_.in_contact(false);
    set_xyz(msg_.proxy(), p);
    set_xyz(msg_.normal(), Eigen::Vector3d::Zero());
    set_xyz(msg_.deflection(), Eigen::Vector3d::Zero());
    set_xyz(msg_.velocity(), Eigen::Vector3d::Zero());
    msg_.penetration_depth(0);
    msg_.contacts().clear();
    msg_.contacts_total(0);
  }


  // ---- scene path: off the loop ------------------------------------------------------
  void on_mesh(const SceneMesh& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    // A mesh not yet taken by the builder is superseded by a newer one of the same id.
    auto it = std::find_if(pending_.begin(), pending_.end(), [&](const SceneMesh& p) { return p.id() == m.id(); });
    if (it != pending_.end()) *it = m;
    else pending_.push_back(m);
    wake_.notify_one();
  }

  static collision::ScenePart to_part(const SceneMesh& m) {
    collision::ScenePart p;
    p.id = m.id();
    if (!from_msg(m.pose(), p.X_SK))
      throw collision::MeshError("scene_mesh '" + p.id + "': pose is not finite or not a unit quaternion");
    from_msg(m.mesh(), p.mesh.vertices, p.mesh.triangles);
    return p;
  }

  void run_builder() {
    // Below the query thread: on a loaded machine a BVH build must not delay contacts.
    setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      wake_.wait_for(lock, std::chrono::milliseconds(20));
      delete retired_.exchange(nullptr, std::memory_order_acq_rel);  // the loop is done with it
      const auto now = std::chrono::steady_clock::now();
      if (announce_ && now - last_announce_ >= std::chrono::seconds(1)) {
        announce_ = false;
        last_announce_ = now;
        lock.unlock();
        announce_scene();
        lock.lock();
        continue;
      }
      if (pending_.empty()) continue;
      std::deque<SceneMesh> work;
      work.swap(pending_);
      lock.unlock();
      bool changed = false;
      std::string error;
      for (const SceneMesh& m : work) {
        try {
          if (m.id().empty()) throw collision::MeshError("scene_mesh without an id");
          auto it = std::find_if(parts_.begin(), parts_.end(), [&](const auto& p) { return p.id == m.id(); });
          if (m.mesh().triangles().empty()) {  // removal
            stamps_.erase(m.id());
            if (it != parts_.end()) parts_.erase(it), changed = true;
            continue;
          }
          const auto rev = revisions_.find(m.id());
          if (rev != revisions_.end() && m.revision() <= rev->second) continue;  // stale or repeated
          collision::ScenePart p = to_part(m);
          collision::TriangleMesh check = p.mesh;
          collision::validate(check);  // reject before it can replace a good mesh
          revisions_[m.id()] = m.revision();
          stamps_[m.id()] = to_ns(m.header().stamp());
          if (it != parts_.end()) *it = std::move(p);
          else parts_.push_back(std::move(p));
          changed = true;
        } catch (const std::exception& e) {
          error = std::string("scene_mesh rejected: ") + e.what();
        }
      }
      std::unique_ptr<Scene> built;
      if (changed) {
        try {
          built = parts_.empty() ? std::make_unique<Scene>() : build(parts_);  // empty: no scene
        } catch (const std::exception& e) {
          error = std::string("scene rebuild failed: ") + e.what();
        }
      }
      if (!error.empty()) note_error(error);
      if (built) {
        last_built_ = built.get();
        delete ready_.exchange(built.release(), std::memory_order_acq_rel);  // an unconsumed one is stale
      }
      lock.lock();
      if (changed) announce_ = true;  // announced when the meshes settle, or within a second
    }
  }

  void announce_scene() {
    for (const auto& p : parts_) {
      SceneMesh m;
      m.header().frame_id(psm_ + "_base");
      set_time(m.header().stamp(), dds::now_ns());
      m.id(p.id);
      to_msg(p.X_SK, m.pose());
      to_msg(p.mesh.vertices, p.mesh.triangles, m.mesh());
      scene_pub_->publish(m);
    }
  }

  void stop_builder() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    if (builder_.joinable()) builder_.join();
  }

  collision::SprOptions options_;
  double crease_deg_ = 30;
  std::string psm_;
  size_t publish_contacts_ = 16;
  // Loop-thread state.
  Scene* current_ = nullptr;
  Scene* staged_ = nullptr;  // taken from ready_, warmed, swapped in at the next pose
  ContactState msg_;
  uint64_t rejected_ = 0, truncated_ = 0;
  std::atomic<uint64_t> queries_{0};
  LatencyWindow latency_;
  // Hand-over between builder and loop.
  std::atomic<Scene*> ready_{nullptr}, retired_{nullptr};
  // Builder state.
  std::vector<collision::ScenePart> parts_;
  std::map<std::string, uint32_t> revisions_;
  std::map<std::string, int64_t> stamps_;
  Scene* last_built_ = nullptr;  // the newest scene built (the refit source)
  std::chrono::steady_clock::time_point last_announce_{};
  uint64_t builds_ = 0, refits_ = 0;  // under mutex_
  double last_build_s_ = 0;
  LatencyWindow swap_age_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<SceneMesh> pending_;
  std::string scene_error_;
  bool stop_ = false, announce_ = false;
  std::thread builder_;

  std::unique_ptr<dds::Publisher<ContactState>> contact_pub_;
  std::unique_ptr<dds::Publisher<SceneMesh>> scene_pub_;
  std::unique_ptr<dds::Subscription<TwistStamped>> cv_sub_;
  std::unique_ptr<dds::Subscription<SceneMesh>> mesh_sub_;
  std::unique_ptr<dds::Subscription<PoseStamped>> pose_sub_;
  sem_t wake_query_;
  std::atomic<bool> stop_query_{false};
  std::thread query_thread_;
};

}  // namespace palpate

PALPATE_REGISTER_COMPONENT(palpate::CollisionComponent, "palpate::Collision")
