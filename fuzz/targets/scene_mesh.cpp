// SceneMesh from the wire into the scene the haptic loop queries: the collision component's
// path (collision_component.cpp, on_mesh()): the CDR decode, the pose check, the size check
// before the copy, the mesh conversion, then collision::LiveScene's validation (ids, revisions,
// limits, geometry::validate, the coordinate bound), the build of the SceneModel (FCL's BVH,
// pseudonormals, corner normals), a refit with moved vertices, and contact queries on the
// result with the chosen strategy.
//
// Input: byte 0 picks the contact strategy, the rest is a palpate_msgs/SceneMesh sample
// (encapsulation header + CDR).
// Allowed: an undecodable sample; a refusal (counted in the live scene's status). Checked: a
// query on an accepted mesh returns finite figures (they become a force on the operator's hand).
#include "fuzz_support.hpp"

#include <palpate/collision/live_scene.hpp>
#include <palpate/framework/pose_msgs.hpp>
#include <palpate/framework/stamp.hpp>
#include <palpate/msgs.hpp>

namespace {
using SceneMesh = palpate_msgs::msg::dds_::SceneMesh_;
using namespace palpate;

void check_finite(const collision::ContactResult& r, const char* when) {
  const bool ok = r.n_S.allFinite() && r.deflection_S.allFinite() && r.velocity_S.allFinite() &&
                  std::isfinite(r.depth) && r.p_SoC_S.allFinite() && r.p_SoP_S.allFinite();
  if (!ok) fuzz::finding(std::string("a query ") + when + " returned a non-finite contact");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  SceneMesh m;
  if (!dds::type_support<SceneMesh>().deserialize(data + 1, size - 1, &m)) return 0;
  collision::LiveSceneOptions options;
  options.query.strategy = static_cast<collision::Strategy>(data[0] % 4);
  try {
    collision::LiveScene live(options, {});
    collision::MeshUpdate u;
    u.part.id = m.id();
    u.revision = m.revision();
    u.stamp_ns = to_ns(m.header().stamp());
    if (!from_msg(m.pose(), u.part.X_SK)) return 0;  // refused by the component
    if (!collision::check_mesh_size(options.limits, m.mesh().vertices().size(), m.mesh().triangles().size()).empty())
      return 0;
    from_msg(m.mesh(), u.part.mesh.vertices, u.part.mesh.triangles);
    const collision::MeshUpdate first = u;
    live.submit(u);
    if (!live.update().changed) return 0;
    const collision::LiveSceneStatus status = live.status();
    if (status.error.find("rejected") != std::string::npos) return 0;
    if (live.parts().size() != 1) fuzz::finding("an accepted mesh did not become the scene's one part");
    // The loop side: take the built scene in, query at and around the first vertex.
    const Eigen::Vector3d p = first.part.X_SK * first.part.mesh.vertices.at(first.part.mesh.triangles.at(0)(0));
    const Eigen::Vector3d v(0.01, 0, 0);
    live.stage(p, v);
    live.swap_in();
    if (collision::SprQuery* q = live.query()) {
      check_finite(q->query(p, v), "at a vertex");
      check_finite(q->query(p + Eigen::Vector3d(0.004, -0.003, 0.002), v), "beside a vertex");
    }
    // The same topology with every vertex moved: the refit path.
    u.revision = first.revision + 1;
    for (Eigen::Vector3d& x : u.part.mesh.vertices) x += Eigen::Vector3d(1e-4, -2e-4, 3e-4);
    live.submit(u);
    live.wait(std::chrono::milliseconds(0));  // the builder frees the scene the loop gave back
    live.update();
    live.stage(p, v);
    live.swap_in();
    if (collision::SprQuery* q = live.query()) check_finite(q->query(p, v), "after the refit");
  } catch (const geometry::MeshError&) {  // the documented build failures (LiveScene's constructor, SceneModel)
    return 0;
  } catch (...) {
    fuzz::unexpected_exception("collision::LiveScene");
  }
  return 0;
}
