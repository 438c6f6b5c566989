#include <palpate/collision/live_scene.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>


namespace palpate::collision {

using geometry::MeshError;
using geometry::ScenePart;
using geometry::TriangleMesh;

namespace {
/// A submitted mesh refused by apply(), and why.
struct Refusal {
  Rejection reason;
  std::string why;
};

/// The farthest vertex of `part` from S's origin, placed by X_SK (m).
double farthest_m(const ScenePart& part) {
  double r2 = 0;
  for (const auto& v : part.mesh.vertices) r2 = std::max(r2, (part.X_SK * v).squaredNorm());
  return std::sqrt(r2);
}

std::string metres(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g m", m);
  return b;
}
}  // namespace

const char* to_string(Rejection r) {
  switch (r) {
    case Rejection::malformed: return "malformed";
    case Rejection::too_large: return "too_large";
    case Rejection::out_of_bounds: return "out_of_bounds";
  }
  return "?";
}

std::string check_mesh_size(const SceneLimits& limits, size_t vertices, size_t triangles) {
  if (triangles > limits.max_mesh_triangles)
    return std::to_string(triangles) + " triangles, more than max_mesh_triangles " + std::to_string(limits.max_mesh_triangles);
  if (vertices > limits.max_mesh_vertices)
    return std::to_string(vertices) + " vertices, more than max_mesh_vertices " + std::to_string(limits.max_mesh_vertices);
  return "";
}

LiveScene::LiveScene(const LiveSceneOptions& options, std::vector<ScenePart> parts)
    : options_(options), parts_(std::move(parts)) {
  for (const ScenePart& p : parts_)
    if (const double r = farthest_m(p); !(r <= options_.limits.max_coordinate_m))
      throw MeshError((p.file.empty() ? "part '" + p.id + "'" : p.file) + ": a vertex " + metres(r) +
                      " from the scene origin, beyond max_coordinate_m " + metres(options_.limits.max_coordinate_m));
  current_ = parts_.empty() ? std::make_unique<Scene>() : build(nullptr);
}

LiveScene::~LiveScene() = default;

void LiveScene::submit(MeshUpdate update) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = std::find_if(pending_.begin(), pending_.end(),
                         [&](const MeshUpdate& p) { return p.part.id == update.part.id; });
  if (it != pending_.end()) {
    *it = std::move(update);
  } else if (pending_.size() >= options_.limits.max_parts) {  // many ids at once: the queue stays bounded
    record(update.part.id, Rejection::too_large, "more than max_parts " + std::to_string(options_.limits.max_parts) + " meshes queued");
    return;
  } else {
    pending_.push_back(std::move(update));
  }
  wake_.notify_one();
}

void LiveScene::reject(const std::string& id, Rejection reason, const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  record(id, reason, why);
}

void LiveScene::record(const std::string& id, Rejection reason, const std::string& why) {
  ++status_.rejected[static_cast<int>(reason)];
  refused_[id] = why;
}

LiveSceneStatus LiveScene::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  LiveSceneStatus st = status_;
  st.error = build_problem_;
  for (const auto& [id, why] : refused_)
    st.error += (st.error.empty() ? "" : "; ") + ("scene_mesh '" + id + "' rejected: ") + why;
  return st;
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
  if (id.empty()) throw Refusal{Rejection::malformed, "no id"};
  auto it = std::find_if(parts_.begin(), parts_.end(), [&](const ScenePart& p) { return p.id == id; });
  const auto accepted = [&] {
    std::lock_guard<std::mutex> lock(mutex_);
    refused_.erase(id);
  };
  if (u.part.mesh.triangles.empty()) {  // removal
    stamps_.erase(id);
    accepted();
    if (it == parts_.end()) return false;
    parts_.erase(it);
    return true;
  }
  const auto rev = revisions_.find(id);
  if (rev != revisions_.end() && u.revision <= rev->second) return false;  // stale or repeated
  const SceneLimits& limits = options_.limits;
  if (std::string why = check_mesh_size(limits, u.part.mesh.vertices.size(), u.part.mesh.triangles.size()); !why.empty())
    throw Refusal{Rejection::too_large, why};
  size_t scene_triangles = u.part.mesh.triangles.size();
  for (const ScenePart& p : parts_)
    if (p.id != id) scene_triangles += p.mesh.triangles.size();
  if (scene_triangles > limits.max_scene_triangles)
    throw Refusal{Rejection::too_large, "the scene would hold " + std::to_string(scene_triangles) +
                                            " triangles, more than max_scene_triangles " + std::to_string(limits.max_scene_triangles)};
  if (it == parts_.end() && parts_.size() >= limits.max_parts)
    throw Refusal{Rejection::too_large, "the scene holds max_parts " + std::to_string(limits.max_parts) + " meshes"};
  TriangleMesh check = u.part.mesh;
  try {
    geometry::validate(check, "mesh");  // reject before it can replace a good mesh
  } catch (const MeshError& e) {
    throw Refusal{Rejection::malformed, e.what()};
  }
  // After validation: every vertex is finite here.
  if (const double r = farthest_m(u.part); r > limits.max_coordinate_m)
    throw Refusal{Rejection::out_of_bounds,
                  "a vertex " + metres(r) + " from the scene origin, beyond max_coordinate_m " + metres(limits.max_coordinate_m)};
  revisions_[id] = u.revision;
  stamps_[id] = u.stamp_ns;
  if (it != parts_.end()) *it = u.part;
  else parts_.push_back(u.part);
  accepted();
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
  if (options_.shaft.spheres > 0) scene->shaft = std::make_unique<ShaftQuery>(*scene->model, options_.shaft);
  for (const auto& [id, stamp] : stamps_) scene->stamp_ns = std::max(scene->stamp_ns, stamp);
  newest_ = scene->model;
  if (refitted) *refitted = refit;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard<std::mutex> lock(mutex_);
  (refit ? status_.refits : status_.builds) += 1;
  status_.last_build_s = seconds;
  const size_t degenerate = scene->model->report().degenerate_removed;
  build_problem_ = degenerate ? "scene: removed " + std::to_string(degenerate) + " degenerate triangle(s)" : "";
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
    } catch (const Refusal& r) {
      std::lock_guard<std::mutex> lock(mutex_);
      record(u.part.id, r.reason, r.why);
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
    build_problem_ = error;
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
