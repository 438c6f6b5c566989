// Spherical proxy region (SPR) against a scene mesh, with FCL (paper section 3, Algorithm 1).
//
// A SceneModel is built once per mesh (validation, FCL BVH, face normals and angle-weighted
// vertex/edge pseudonormals); an SprQuery holds the FCL request/result and its outputs and
// answers one query per PSM pose. FCL facts this code relies on (reference.md §5): one
// contact per touched triangle with the triangle in b1, normal = from the triangle's closest
// point towards the sphere centre, penetration_depth = distance − radius (negative),
// truncation by tree order, and no contact at all once the centre is deeper than r inside.
//
// Strategies (all in frame S of the mesh and the tool tip):
//   paper_average  Algorithm 1 as written: n = normalised sum of the contacts' normals,
//                  δx = (n·δx_total) n with δx_total = depth of the deepest contact along n,
//                  ẋ = (n·v) n — the baseline.
//   nearest        the nearest surface point over all touched triangles; its feature's
//                  angle-weighted pseudonormal tells inside from outside, so the normal is
//                  the continuous direction from that point to the centre (flipped inside)
//                  and depth = r ∓ distance.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate::collision {

class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;  ///< m
  std::vector<Eigen::Vector3i> triangles; ///< vertex indices, counter-clockwise seen from outside
};

struct MeshReport {
  size_t degenerate_removed = 0;
};

/// Throws MeshError on an empty mesh, non-finite vertices or out-of-range indices; removes
/// degenerate (zero-area or repeated-index) triangles and reports how many.
MeshReport validate(TriangleMesh& mesh);

enum class Strategy { paper_average, nearest };
Strategy parse_strategy(const std::string& name);  ///< throws std::invalid_argument naming the choices
const char* to_string(Strategy s);

struct SceneModelImpl;

class SceneModel {
 public:
  explicit SceneModel(TriangleMesh mesh);  ///< validates; throws MeshError
  ~SceneModel();
  const TriangleMesh& mesh() const;
  const MeshReport& report() const;
  SceneModelImpl& impl() const { return *impl_; }

 private:
  std::unique_ptr<SceneModelImpl> impl_;
};

struct ContactResult {
  bool in_contact = false;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();      ///< unit, out of the surface
  Eigen::Vector3d deflection = Eigen::Vector3d::Zero();  ///< δx on the normal (m)
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();    ///< ẋ on the normal (m/s)
  double depth = 0;                                      ///< m
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();
  size_t contacts = 0;                                   ///< triangles FCL reported
};

struct SprQueryImpl;

class SprQuery {
 public:
  SprQuery(const SceneModel& scene, double radius, Strategy strategy, size_t max_contacts = 2048);
  ~SprQuery();
  /// p_SoT_S: SPR centre (tool tip); v_T_S: its velocity.
  const ContactResult& query(const Eigen::Vector3d& p_SoT_S, const Eigen::Vector3d& v_T_S);
  double radius() const { return radius_; }
  Strategy strategy() const { return strategy_; }

 private:
  const SceneModel& scene_;
  double radius_;
  Strategy strategy_;
  std::unique_ptr<SprQueryImpl> impl_;
  ContactResult result_;
};

}  // namespace palpate::collision
