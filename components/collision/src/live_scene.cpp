#include <palpate/collision/live_scene.hpp>

#include <algorithm>


namespace palpate::collision {

using geometry::MeshError;
using geometry::ScenePart;
using geometry::TriangleMesh;

LiveScene::LiveScene(const LiveSceneOptions& options, std::vector<ScenePart> parts)
    : options_(options), parts_(std::move(parts)) {
  current_ = parts_.empty() ? std::make_unique<Scene>() : build(nullptr);
}

LiveScene::~LiveScene() = default;

void LiveScene::submit(MeshUpdate update) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = std::find_if(pending_.begin(), pending_.end(),
                         [&](const MeshUpdate& p) { return p.part.id == update.part.id; });
  if (it != pending_.end()) *it = std::move(update);
  else pending_.push_back(std::move(update));
  wake_.notify_one();
}

void LiveScene::reject(const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_.error = "scene_mesh rejected: " + why;
}

LiveSceneStatus LiveScene::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

void LiveScene::wake() {
  std::lock_guard<std::mutex> lock(mutex_);
  woken_ = true;
  wake_.notify_one();
}

void LiveScene::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  stop_ = true;
  wake_.notify_all();
}

void LiveScene::resume() {
  std::lock_guard<std::mutex> lock(mutex_);
  stop_ = false;
}

void LiveScene::free_retired() {
  if (retired_.take()) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++status_.freed;
  }
}

bool LiveScene::wait(std::chrono::milliseconds timeout) {
  free_retired();
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait_for(lock, timeout, [&] { return stop_ || woken_ || !pending_.empty(); });
  woken_ = false;
  return !stop_;
}

bool LiveScene::apply(const MeshUpdate& u) {
  const std::string& id = u.part.id;
  if (id.empty()) throw MeshError("scene_mesh without an id");
  auto it = std::find_if(parts_.begin(), parts_.end(), [&](const ScenePart& p) { return p.id == id; });
  if (u.part.mesh.triangles.empty()) {  // removal
    stamps_.erase(id);
    if (it == parts_.end()) return false;
    parts_.erase(it);
    return true;
  }
  const auto rev = revisions_.find(id);
  if (rev != revisions_.end() && u.revision <= rev->second) return false;  // stale or repeated
  TriangleMesh check = u.part.mesh;
  geometry::validate(check);  // reject before it can replace a good mesh
  revisions_[id] = u.revision;
  stamps_[id] = u.stamp_ns;
  if (it != parts_.end()) *it = u.part;
  else parts_.push_back(u.part);
  return true;
}

std::unique_ptr<Scene> LiveScene::build(bool* refitted) {
  const auto t0 = std::chrono::steady_clock::now();
  auto scene = std::make_unique<Scene>();
  TriangleMesh merged = geometry::merge(parts_);
  bool refit = false;
  if (newest_ && newest_->same_topology(merged)) {
    try {
      scene->model = std::make_shared<const SceneModel>(*newest_, merged.vertices);
      refit = true;
    } catch (const MeshError&) {  // a triangle collapsed: build it anew
    }
  }
  if (!scene->model) scene->model = std::make_shared<const SceneModel>(std::move(merged), options_.crease_deg);
  scene->query = std::make_unique<SprQuery>(*scene->model, options_.query);
  for (const auto& [id, stamp] : stamps_) scene->stamp_ns = std::max(scene->stamp_ns, stamp);
  newest_ = scene->model;
  if (refitted) *refitted = refit;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard<std::mutex> lock(mutex_);
  (refit ? status_.refits : status_.builds) += 1;
  status_.last_build_s = seconds;
  if (scene->model->report().degenerate_removed)
    status_.error = "removed " + std::to_string(scene->model->report().degenerate_removed) + " degenerate triangle(s)";
  return scene;
}

UpdateOutcome LiveScene::update() {
  std::deque<MeshUpdate> work;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    work.swap(pending_);
  }
  UpdateOutcome out;
  std::string error;
  for (const MeshUpdate& u : work) {
    try {
      out.changed |= apply(u);
    } catch (const std::exception& e) {
      error = std::string("scene_mesh rejected: ") + e.what();
    }
  }
  std::unique_ptr<Scene> built;
  if (out.changed) {
    try {
      if (parts_.empty()) {
        built = std::make_unique<Scene>();
        newest_.reset();
      } else {
        built = build(&out.refit);
      }
    } catch (const std::exception& e) {
      error = std::string("scene rebuild failed: ") + e.what();
    }
  }
  if (!error.empty()) {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.error = error;
  }
  if (built && ready_.exchange(std::move(built))) {  // the loop never took the last one: stale
    std::lock_guard<std::mutex> lock(mutex_);
    ++status_.freed;
  }
  return out;
}

void LiveScene::stage(const Eigen::Vector3d& p_SoT_S, const Eigen::Vector3d& v_T_S) {
  if (staged_ || !retired_.empty()) return;  // the builder has not freed the last one yet
  staged_ = ready_.take();
  if (!staged_ || !staged_->query) return;
  if (current_->query) staged_->query->continue_from(*current_->query);
  staged_->query->query(p_SoT_S, v_T_S);
}

int64_t LiveScene::swap_in() {
  if (!staged_ || !retired_.empty()) return -1;
  // Before the old scene goes back: once in retired_ the builder may free it at any time.
  if (staged_->query && current_->query) staged_->query->continue_from(*current_->query);
  retired_.try_put(current_);  // empty, and only this thread fills it: always succeeds
  current_ = std::move(staged_);
  return current_->stamp_ns;
}

}  // namespace palpate::collision
