// collision::LiveScene — the scene the haptic loop queries while new meshes arrive.
//
// Meshes arrive by id (MeshUpdate): a newer revision replaces its id, an older or equal one
// is ignored, an empty mesh removes the id, a malformed one is rejected without touching the
// scene. The builder side merges the parts and builds a SceneModel and its SprQuery off the
// loop — refitted from the previous model when only vertices moved (a sensed surface
// breathing), built anew otherwise — and hands the finished Scene to the loop side.
//
// Three kinds of caller, one thread each:
//   any thread    submit(), reject(), status(), wake()
//   builder       wait(), update(), parts(); frees every scene the loop gave back
//   loop          current(), stage(), swap_in(): no allocation, no lock, no free
//
// Hand-over (each slot a Mailbox: one atomic pointer, std::unique_ptr in and out):
//   builder ──ready──▶ loop: stage() takes the newest built scene after a contact is out and
//       warms it with one query at the current pose (the first query on a new mesh is
//       mostly cache misses and the proxy settling onto the moved surface — off a contact's
//       latency this way); swap_in() at the next pose makes it current, the proxy carried
//       over (SprQuery::continue_from).
//   loop ──retired──▶ builder: the scene swapped out, freed by the builder. stage() takes a
//       new scene only once the builder emptied that slot, so the loop never holds two.
// An unconsumed ready scene is replaced by a newer one (the builder frees the stale one).
#pragma once

#include <palpate/collision/mailbox.hpp>
#include <palpate/collision/shaft_query.hpp>
#include <palpate/collision/spr_query.hpp>
#include <palpate/geometry/scene_io.hpp>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace palpate::collision {

using geometry::ScenePart;

/// One mesh for the scene, as it arrives (from a topic or anywhere else).
struct MeshUpdate {
  geometry::ScenePart part;          ///< id, X_SK and the mesh in K; no triangles: remove the id
  uint32_t revision = 0;   ///< per id: only a newer revision replaces a mesh
  int64_t stamp_ns = 0;    ///< when the mesh was measured (0: unknown)
};

/// What the loop queries: a model and the query buffers made for it. No query: the scene is
/// empty (every part removed).
struct Scene {
  std::shared_ptr<const SceneModel> model;  ///< shared with the builder as the refit source
  std::unique_ptr<SprQuery> query;          ///< refers to *model (declared after it: freed first)
  std::unique_ptr<ShaftQuery> shaft;        ///< likewise; null when the shaft has no spheres
  int64_t stamp_ns = 0;                     ///< newest stamp among the meshes it holds (0: none)
};

/// What a submitted mesh may ask for. A topic is input from anyone on the domain: without
/// bounds one 2 M-triangle mesh took the process to 1.6 GB and built for 11 s.
struct SceneLimits {
  size_t max_mesh_triangles = 1'000'000;  ///< per mesh (an organized VGA cloud makes ~612 k)
  size_t max_mesh_vertices = 1'000'000;   ///< per mesh
  size_t max_scene_triangles = 1'500'000; ///< all parts together, scene file's included
  size_t max_parts = 64;                  ///< ids in the scene and queued
  double max_coordinate_m = 10;           ///< |p_SoV_S| of every vertex, placed by X_SK (m)
};

/// Why a mesh was refused (counted per reason in LiveSceneStatus).
enum class Rejection { malformed, too_large, out_of_bounds };
constexpr int kRejectionKinds = 3;
const char* to_string(Rejection r);

/// "" if a mesh of this size may enter, else why not. Cheap: a topic callback asks before
/// it copies the mesh.
std::string check_mesh_size(const SceneLimits& limits, size_t vertices, size_t triangles);

struct LiveSceneOptions {
  SprOptions query;
  ShaftOptions shaft;      ///< spheres along the PSM shaft (0: the tip only)
  double crease_deg = 30;  ///< SceneModel's crease angle (deg)
  SceneLimits limits;
};

struct LiveSceneStatus {
  uint64_t builds = 0, refits = 0;  ///< scenes built anew / refitted, the initial one included
  uint64_t freed = 0;               ///< scenes freed by the builder (given back or stale)
  uint64_t rejected[kRejectionKinds] = {};  ///< meshes refused, by Rejection
  double last_build_s = 0;          ///< the newest scene's build or refit time
  /// The problems that stand now ("" none): the last refusal of each id, until a mesh of
  /// that id is accepted or removed; a failed build until one succeeds; degenerate
  /// triangles dropped from the current scene.
  std::string error;
};

/// What one update() did.
struct UpdateOutcome {
  bool changed = false;   ///< the set of parts changed (a new scene was handed over, or failed)
  bool refit = false;     ///< the new scene was refitted from the previous one
};

class LiveScene {
 public:
  /// Builds the first scene from `parts` (none: an empty scene) and makes it current.
  /// Throws geometry::MeshError from SceneModel, for parts beyond options.limits'
  /// coordinate bound, or std::invalid_argument from SprQuery.
  LiveScene(const LiveSceneOptions& options, std::vector<geometry::ScenePart> parts);
  ~LiveScene();
  LiveScene(const LiveScene&) = delete;
  LiveScene& operator=(const LiveScene&) = delete;

  // ---- any thread ----
  /// Queues a mesh; a queued one of the same id not yet taken by update() is superseded.
  void submit(MeshUpdate update);
  /// Records a mesh of `id` the caller refused before submitting it (a malformed pose, too
  /// many triangles): counted, and named in status().error until `id`'s next good mesh.
  void reject(const std::string& id, Rejection reason, const std::string& why);
  LiveSceneStatus status() const;
  /// Makes wait() return now (e.g. for work the builder's owner has besides updates).
  void wake();
  /// Makes every wait() return false, until resume().
  void stop();
  /// Lets wait() wait again (a builder thread started anew, e.g. at a component's activate).
  void resume();

  // ---- builder thread ----
  /// Frees what the loop gave back, then waits up to `timeout` for a submitted mesh.
  /// Returns false once stop() was called.
  bool wait(std::chrono::milliseconds timeout);
  /// Applies the queued meshes and, if the parts changed, builds the new scene and hands it
  /// to the loop. Errors go to status().error.
  UpdateOutcome update();
  /// The parts as they stand (the scene file's and the accepted meshes).
  const std::vector<geometry::ScenePart>& parts() const { return parts_; }

  // ---- loop thread: no allocation, no lock, no free ----
  /// The scene to query now (never null; its query is null while the scene is empty).
  const Scene& current() const { return *current_; }
  SprQuery* query() { return current_->query.get(); }
  ShaftQuery* shaft() { return current_->shaft.get(); }
  /// After a contact is out: takes a ready scene, if any and if the builder has freed the
  /// last one given back, and warms it with one query at (p_SoT_S, v_T_S).
  void stage(const Eigen::Vector3d& p_SoT_S, const Eigen::Vector3d& v_T_S);
  /// At the next pose: a staged scene becomes current and the old one goes back to the
  /// builder. Returns the new scene's stamp_ns (0 if it has none), or -1 if nothing changed.
  int64_t swap_in();

 private:
  bool apply(const MeshUpdate& u);  // true when the parts changed; throws Refusal on a bad mesh
  void record(const std::string& id, Rejection reason, const std::string& why);  // under mutex_
  std::unique_ptr<Scene> build(bool* refitted);
  void free_retired();

  const LiveSceneOptions options_;
  // Loop-thread state.
  std::unique_ptr<Scene> current_, staged_;
  // Hand-over.
  Mailbox<Scene> ready_, retired_;
  // Builder-thread state.
  std::vector<geometry::ScenePart> parts_;
  std::map<std::string, uint32_t> revisions_;
  std::map<std::string, int64_t> stamps_;
  std::shared_ptr<const SceneModel> newest_;  // the newest model built: the refit source
  // Shared, under mutex_.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<MeshUpdate> pending_;
  LiveSceneStatus status_;                   // error is made from the two below
  std::map<std::string, std::string> refused_;  // id → why its last mesh was refused
  std::string build_problem_;                // the last build's failure or repair ("" none)
  bool stop_ = false, woken_ = false;
};

}  // namespace palpate::collision
