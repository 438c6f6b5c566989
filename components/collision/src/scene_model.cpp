#include "scene_model_data.hpp"
#include "obb_fitter.hpp"

#include <algorithm>
#include <cmath>

namespace palpate::collision {

using geometry::MeshError;
using geometry::TriangleMesh;

namespace {
double corner_angle(const TriangleMesh& m, const Eigen::Vector3i& f, int k) {
  const auto& V = m.vertices;
  const Eigen::Vector3d a = (V[f((k + 1) % 3)] - V[f(k)]).normalized();
  const Eigen::Vector3d b = (V[f((k + 2) % 3)] - V[f(k)]).normalized();
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0));
}

// Edges by sorting (vertex pair, triangle edge) keys instead of a map: a sensed mesh of
// 10^5 triangles arrives many times a second.
std::shared_ptr<const Topology> build_topology(const TriangleMesh& m) {
  auto topo = std::make_shared<Topology>();
  Topology& g = *topo;
  const auto& T = m.triangles;
  const size_t nt = T.size(), nv = m.vertices.size();
  std::vector<std::pair<uint64_t, int>> keys;
  keys.reserve(3 * nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint64_t i = static_cast<uint32_t>(T[t](k)), j = static_cast<uint32_t>(T[t]((k + 1) % 3));
      keys.emplace_back(std::min(i, j) << 32 | std::max(i, j), static_cast<int>(3 * t + k));
    }
  std::sort(keys.begin(), keys.end());
  g.edge_of.resize(nt);
  g.edge_faces.reserve(keys.size());
  for (size_t a = 0; a < keys.size();) {
    size_t b = a;
    const int e = static_cast<int>(g.edge_begin.size());
    g.edge_begin.push_back(static_cast<int>(g.edge_faces.size()));
    for (; b < keys.size() && keys[b].first == keys[a].first; ++b) {
      g.edge_of[keys[b].second / 3][keys[b].second % 3] = e;
      g.edge_faces.push_back(keys[b].second / 3);
    }
    a = b;
  }
  g.edge_begin.push_back(static_cast<int>(g.edge_faces.size()));
  g.corner_begin.assign(nv + 1, 0);
  for (const auto& f : T)
    for (int k = 0; k < 3; ++k) ++g.corner_begin[f(k) + 1];
  for (size_t v = 0; v < nv; ++v) g.corner_begin[v + 1] += g.corner_begin[v];
  g.corners.resize(3 * nt);
  std::vector<int> fill(g.corner_begin.begin(), g.corner_begin.end() - 1);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) g.corners[fill[T[t](k)]++] = {static_cast<int>(t), k};
  return topo;
}

// Everything that depends on the vertex positions: normals, smoothness, bounding spheres.
void compute_geometry(SceneModelImpl& s) {
  const Topology& g = *s.topology;
  const auto& V = s.mesh.vertices;
  const auto& T = s.mesh.triangles;
  const size_t nt = T.size();
  const double cos_crease = std::cos(s.crease_deg * M_PI / 180);
  s.face_normal.resize(nt);
  s.vertex_normal.assign(V.size(), Eigen::Vector3d::Zero());
  std::vector<std::array<double, 3>> angle(nt);  // each corner's angle, once (acos is the cost)
  for (size_t t = 0; t < nt; ++t) {
    const Eigen::Vector3i& f = T[t];
    s.face_normal[t] = (V[f(1)] - V[f(0)]).cross(V[f(2)] - V[f(0)]).normalized();
    for (int k = 0; k < 3; ++k) {
      angle[t][k] = corner_angle(s.mesh, f, k);
      s.vertex_normal[f(k)] += angle[t][k] * s.face_normal[t];
    }
  }
  s.edge_normal.resize(nt);
  s.edge_smooth.resize(nt);
  s.vertex_smooth.assign(V.size(), true);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int e = g.edge_of[t][k];
      const int* faces = g.edge_faces.data() + g.edge_begin[e];
      const int count = g.edge_begin[e + 1] - g.edge_begin[e];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();  // (Eigen vectors are not zero-initialised)
      for (int q = 0; q < count; ++q) sum += s.face_normal[faces[q]];
      s.edge_normal[t][k] = sum;
      // Smooth: exactly two faces (a manifold interior edge) meeting within the crease angle.
      const bool smooth = count == 2 && s.face_normal[faces[0]].dot(s.face_normal[faces[1]]) >= cos_crease;
      s.edge_smooth[t][k] = smooth;
      if (!smooth) s.vertex_smooth[T[t](k)] = s.vertex_smooth[T[t]((k + 1) % 3)] = false;
    }
  // Corner normals: angle-weighted over the faces at the vertex within the crease angle of
  // this face (smoothing groups), so shading never blends across a sharp edge.
  s.corner_normal.resize(nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int v = T[t](k);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int q = g.corner_begin[v]; q < g.corner_begin[v + 1]; ++q) {
        const auto [h, c] = g.corners[q];
        if (s.face_normal[h].dot(s.face_normal[t]) >= cos_crease) sum += angle[h][c] * s.face_normal[h];
      }
      s.corner_normal[t][k] = sum.norm() > 1e-12 ? Eigen::Vector3d(sum.normalized()) : s.face_normal[t];
    }
  s.bound.resize(nt);
  for (size_t t = 0; t < nt; ++t) {
    const Eigen::Vector3d c = (V[T[t](0)] + V[T[t](1)] + V[T[t](2)]) / 3;
    double rad = 0;
    for (int k = 0; k < 3; ++k) rad = std::max(rad, (V[T[t](k)] - c).norm());
    s.bound[t] << c, rad;
  }
  Eigen::Vector3d lo = V[0], hi = V[0];
  for (const auto& v : V) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  s.centre = (lo + hi) / 2;
  s.extent = (hi - lo).norm() / 2;
}
}  // namespace

SceneModel::SceneModel(TriangleMesh mesh, double crease_deg) : impl_(std::make_unique<SceneModelImpl>()) {
  SceneModelImpl& s = *impl_;
  s.report = validate(mesh);
  s.mesh = std::move(mesh);
  s.crease_deg = crease_deg;
  s.topology = build_topology(s.mesh);
  compute_geometry(s);
  std::vector<fcl::Vector3d> verts(s.mesh.vertices.begin(), s.mesh.vertices.end());
  std::vector<fcl::Triangle> tris;
  tris.reserve(s.mesh.triangles.size());
  for (const auto& f : s.mesh.triangles) tris.emplace_back(f(0), f(1), f(2));
  s.bvh = std::make_shared<fcl::BVHModel<fcl::OBBd>>();
  s.bvh->bv_fitter.reset(new FastObbFitter);
  s.bvh->beginModel();
  s.bvh->addSubModel(verts, tris);
  s.bvh->endModel();
  s.object = std::make_unique<fcl::CollisionObjectd>(s.bvh, fcl::Transform3d::Identity());
}

SceneModel::SceneModel(const SceneModel& previous, std::vector<Eigen::Vector3d> vertices)
    : impl_(std::make_unique<SceneModelImpl>()) {
  const SceneModelImpl& p = *previous.impl_;
  SceneModelImpl& s = *impl_;
  if (vertices.size() != p.mesh.vertices.size())
    throw MeshError("refit: " + std::to_string(vertices.size()) + " vertices for a topology of " +
                    std::to_string(p.mesh.vertices.size()));
  for (size_t i = 0; i < vertices.size(); ++i)
    if (!vertices[i].allFinite()) throw MeshError("mesh: vertex " + std::to_string(i) + " is not finite");
  for (size_t t = 0; t < p.mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& f = p.mesh.triangles[t];
    if ((vertices[f(1)] - vertices[f(0)]).cross(vertices[f(2)] - vertices[f(0)]).norm() < 1e-14)
      throw MeshError("refit: triangle " + std::to_string(t) + " became degenerate");
  }
  s.mesh.vertices = std::move(vertices);
  s.mesh.triangles = p.mesh.triangles;
  s.mesh.part = p.mesh.part;
  s.crease_deg = p.crease_deg;
  s.topology = p.topology;
  compute_geometry(s);
  // A copy of the tree (the old model may still be in use by the loop), refitted bottom-up.
  s.bvh = std::make_shared<fcl::BVHModel<fcl::OBBd>>(*p.bvh);
  for (int i = 0; i < s.bvh->num_vertices; ++i) s.bvh->vertices[i] = s.mesh.vertices[i];
  refit_obb(*s.bvh, s.mesh);
  s.bvh->computeLocalAABB();
  s.object = std::make_unique<fcl::CollisionObjectd>(s.bvh, fcl::Transform3d::Identity());
}

bool SceneModel::same_topology(const TriangleMesh& mesh) const {
  const TriangleMesh& m = impl_->mesh;
  // (validate() fills an empty part list with zeros: an empty one matches all-zero parts.)
  const bool parts = mesh.part.empty() ? std::all_of(m.part.begin(), m.part.end(), [](int q) { return q == 0; })
                                       : mesh.part == m.part;
  return impl_->report.degenerate_removed == 0 && mesh.vertices.size() == m.vertices.size() &&
         mesh.triangles == m.triangles && parts;
}

SceneModel::~SceneModel() = default;
const TriangleMesh& SceneModel::mesh() const { return impl_->mesh; }
const MeshReport& SceneModel::report() const { return impl_->report; }

}  // namespace palpate::collision
