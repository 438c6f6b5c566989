#include <palpate/spr_collision.hpp>

#include <fcl/fcl.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <utility>

namespace palpate::collision {

Strategy parse_strategy(const std::string& name) {
  if (name == "paper_average") return Strategy::paper_average;
  if (name == "paper_plane") return Strategy::paper_plane;
  if (name == "nearest") return Strategy::nearest;
  if (name == "proxy") return Strategy::proxy;
  throw std::invalid_argument("unknown contact strategy '" + name +
                              "' (expected paper_average, paper_plane, nearest or proxy)");
}

const char* to_string(Strategy s) {
  switch (s) {
    case Strategy::paper_average: return "paper_average";
    case Strategy::paper_plane: return "paper_plane";
    case Strategy::nearest: return "nearest";
    case Strategy::proxy: return "proxy";
  }
  return "?";
}

MeshReport validate(TriangleMesh& m) {
  MeshReport r;
  if (m.vertices.empty() || m.triangles.empty()) throw MeshError("mesh: no vertices or no triangles");
  if (!m.part.empty() && m.part.size() != m.triangles.size())
    throw MeshError("mesh: " + std::to_string(m.part.size()) + " part indices for " +
                    std::to_string(m.triangles.size()) + " triangles");
  for (size_t i = 0; i < m.vertices.size(); ++i)
    if (!m.vertices[i].allFinite()) throw MeshError("mesh: vertex " + std::to_string(i) + " is not finite");
  std::vector<Eigen::Vector3i> kept;
  std::vector<int> kept_part;
  kept.reserve(m.triangles.size());
  kept_part.reserve(m.triangles.size());
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const Eigen::Vector3i& f = m.triangles[t];
    for (int k = 0; k < 3; ++k)
      if (f(k) < 0 || static_cast<size_t>(f(k)) >= m.vertices.size())
        throw MeshError("mesh: triangle " + std::to_string(t) + " refers to vertex " + std::to_string(f(k)) +
                        " of " + std::to_string(m.vertices.size()));
    const Eigen::Vector3d n = (m.vertices[f(1)] - m.vertices[f(0)]).cross(m.vertices[f(2)] - m.vertices[f(0)]);
    if (f(0) == f(1) || f(1) == f(2) || f(0) == f(2) || n.norm() < 1e-14) {
      ++r.degenerate_removed;
      continue;
    }
    kept.push_back(f);
    kept_part.push_back(m.part.empty() ? 0 : m.part[t]);
  }
  if (kept.empty()) throw MeshError("mesh: every triangle is degenerate");
  m.triangles.swap(kept);
  m.part.swap(kept_part);
  return r;
}

// What depends only on the triangle list, computed once per topology and shared by every
// model refitted from it: which faces meet at each edge, which corners meet at each vertex
// (compressed rows: faces of edge e are edge_faces[edge_begin[e] .. edge_begin[e + 1]]).
struct Topology {
  std::vector<std::array<int, 3>> edge_of;  // triangle edge k = (k, k+1) → edge index
  std::vector<int> edge_begin, edge_faces;
  std::vector<int> corner_begin;             // per vertex
  std::vector<std::pair<int, int>> corners;  // (triangle, corner)
};

struct SceneModelImpl {
  TriangleMesh mesh;
  MeshReport report;
  double crease_deg = 30;
  std::shared_ptr<const Topology> topology;
  std::shared_ptr<fcl::BVHModel<fcl::OBBd>> bvh;
  std::unique_ptr<fcl::CollisionObjectd> object;
  std::vector<Eigen::Vector3d> face_normal;                  // unit
  std::vector<Eigen::Vector3d> vertex_normal;                // angle-weighted pseudonormals
  std::vector<std::array<Eigen::Vector3d, 3>> edge_normal;   // edge k = (k, k+1) of each triangle: sum of its faces' normals
  std::vector<std::array<Eigen::Vector3d, 3>> corner_normal; // unit, shading normals of each corner
  std::vector<std::array<bool, 3>> edge_smooth;              // both faces within the crease angle
  std::vector<bool> vertex_smooth;                           // every edge at the vertex smooth
  std::vector<Eigen::Vector4d> bound;  // per triangle: bounding sphere centre (xyz) and radius (w)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double extent = 0;  // half the bounding box diagonal
};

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

namespace {
// Sets box b (its axes kept) to bound the points.
template <int N>
void fit_extents(fcl::OBBd& b, const Eigen::Vector3d (&points)[N]) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Eigen::Vector3d& v : points) {
    const Eigen::Vector3d l = b.axis.transpose() * v;
    lo = lo.cwiseMin(l);
    hi = hi.cwiseMax(l);
  }
  b.To = b.axis * ((lo + hi) / 2);
  b.extent = (hi - lo) / 2;
}

void refit_obb_node(fcl::BVHModel<fcl::OBBd>& bvh, const TriangleMesh& m, int id) {
  fcl::BVNode<fcl::OBBd>& node = bvh.getBV(id);
  if (node.isLeaf()) {  // FCL's trees end in one triangle per leaf
    const Eigen::Vector3i& f = m.triangles[node.primitiveId()];
    const Eigen::Vector3d corners[3] = {m.vertices[f(0)], m.vertices[f(1)], m.vertices[f(2)]};
    fit_extents(node.bv, corners);
    return;
  }
  refit_obb_node(bvh, m, node.leftChild());
  refit_obb_node(bvh, m, node.rightChild());
  Eigen::Vector3d corners[16];
  for (int c = 0; c < 2; ++c) {
    const fcl::OBBd& k = bvh.getBV(c == 0 ? node.leftChild() : node.rightChild()).bv;
    for (int i = 0; i < 8; ++i)
      corners[8 * c + i] = k.To + k.axis * Eigen::Vector3d((i & 1 ? 1 : -1) * k.extent(0), (i & 2 ? 1 : -1) * k.extent(1),
                                                            (i & 4 ? 1 : -1) * k.extent(2));
  }
  fit_extents(node.bv, corners);
}

void refit_obb(fcl::BVHModel<fcl::OBBd>& bvh, const TriangleMesh& m) { refit_obb_node(bvh, m, 0); }

// FCL's OBB fitter, with the same boxes but cheaper: FCL diagonalises each node's covariance
// by Jacobi iterations over all its vertices, then projects them (together 60 % of a
// 16k-triangle build); here the covariance of a sample of the node's triangles, a closed-form
// 3 × 3 eigen-solve, and for a leaf its triangle's own frame (normal, longest edge). Axis 0 stays the direction of largest spread, which FCL's splitter
// cuts across, so the trees keep FCL's shape.
class FastObbFitter : public fcl::detail::BVFitterBase<fcl::OBBd> {
 public:
  void set(fcl::Vector3d* v, fcl::Triangle* t, fcl::BVHModelType) override { vertices_ = v, triangles_ = t; }
  void set(fcl::Vector3d* v, fcl::Vector3d*, fcl::Triangle* t, fcl::BVHModelType) override { vertices_ = v, triangles_ = t; }
  void clear() override { vertices_ = nullptr, triangles_ = nullptr; }
  fcl::OBBd fit(unsigned int* primitives, int n) override {
    fcl::OBBd b;
    Eigen::Matrix3d axes;
    if (n == 1) {
      const fcl::Triangle& t = triangles_[primitives[0]];
      const Eigen::Vector3d a = vertices_[t[0]], e1 = vertices_[t[1]] - a, e2 = vertices_[t[2]] - a, e3 = e2 - e1;
      Eigen::Vector3d x = e1.squaredNorm() >= e2.squaredNorm() ? e1 : e2;
      if (e3.squaredNorm() > x.squaredNorm()) x = e3;
      const Eigen::Vector3d z = e1.cross(e2);
      if (x.norm() < 1e-15 || z.norm() < 1e-30) {
        axes.setIdentity();
      } else {
        axes.col(0) = x.normalized();
        axes.col(2) = z.normalized();
        axes.col(1) = axes.col(2).cross(axes.col(0));
      }
    } else {
      // The axes from at most ~64 of the node's triangles (evenly spaced in FCL's order); the
      // extents below from all of them, so the box still bounds every triangle.
      const int stride = std::max(1, n / 64);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
      double count = 0;
      for (int i = 0; i < n; i += stride) {
        const fcl::Triangle& t = triangles_[primitives[i]];
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d& v = vertices_[t[k]];
          mean += v;
          second.noalias() += v * v.transpose();
          count += 1;
        }
      }
      mean /= count;
      const Eigen::Matrix3d cov = second / count - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(cov);  // eigenvalues ascending
      const Eigen::Vector3d a0 = es.eigenvectors().col(2);
      Eigen::Vector3d a1 = es.eigenvectors().col(1);
      a1 -= a1.dot(a0) * a0;
      if (!a0.allFinite() || a1.norm() < 1e-9) {
        axes.setIdentity();
      } else {
        axes.col(0) = a0.normalized();
        axes.col(1) = a1.normalized();
        axes.col(2) = axes.col(0).cross(axes.col(1));
      }
    }
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (int i = 0; i < n; ++i) {
      const fcl::Triangle& t = triangles_[primitives[i]];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d l = axes.transpose() * vertices_[t[k]];
        lo = lo.cwiseMin(l);
        hi = hi.cwiseMax(l);
      }
    }
    b.axis = axes;
    b.To = axes * ((lo + hi) / 2);
    b.extent = (hi - lo) / 2;
    return b;
  }

 private:
  fcl::Vector3d* vertices_ = nullptr;
  fcl::Triangle* triangles_ = nullptr;
};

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
  // A copy of the tree (the old model may still be in use by the loop), refitted bottom-up
  // to the moved vertices. Not FCL's own refit: for OBBs it fits and merges every node with
  // an eigen-decomposition and is slower than a new build (32 vs 29 ms at 16k triangles).
  // Each node keeps its axes and gets new extents: a leaf from its triangle, an inner node
  // from its children's corners — conservative, so every query stays exact.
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

namespace {
/// Closest point on triangle (a, b, c) to p, and which feature holds it: 0..2 vertex index
/// within the triangle, 3..5 edge (k, k+1), 6 the face (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c, int& feature) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return feature = 0, a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return feature = 1, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return feature = 3, a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return feature = 2, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return feature = 5, a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return feature = 4, b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1 / (va + vb + vc);
  return feature = 6, a + ab * (vb * denom) + ac * (vc * denom);
}

/// Barycentric coordinates of q (in the triangle's plane) in (a, b, c).
Eigen::Vector3d barycentric(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::Vector3d& c) {
  const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = q - a;
  const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
  const double den = d00 * d11 - d01 * d01;
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return {1 - v - w, v, w};
}

struct Nearest {
  double distance = INFINITY;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  int triangle = -1;
  int feature = 6;
};

/// Smallest root in (-inf, 1] of a t² + b t + c = 0 that enters the surface (c > 0 outside).
/// Returns 0 when already inside (c ≤ 0) and moving further in (b < 0); > 1 for no hit.
double entry_time(double a, double b, double c) {
  if (c <= 0) return b < 0 ? 0.0 : 2.0;
  if (a < 1e-30) return 2.0;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return 2.0;
  const double t = (-b - std::sqrt(disc)) / (2 * a);
  return t >= 0 ? t : 2.0;
}
}  // namespace

struct SprQueryImpl {
  const SceneModelImpl* s = nullptr;
  std::shared_ptr<fcl::Sphered> sphere;
  std::unique_ptr<fcl::CollisionObjectd> object;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  std::vector<int> candidates;  // triangles of the last gather
  // proxy history
  bool have_proxy = false;
  // After a scene swap: the proxy held outside the old surface may overlap the new one (a
  // sensed surface moves and has noise); the next query pushes it out first. Without this
  // it stays embedded — every sweep starts touching, the proxy cannot move, each query runs
  // all its rounds (0.3 ms instead of 12 µs, found by palpate_sensing_bench) and drags.
  bool recheck = false;
  bool proxy_touching = false;
  Eigen::Vector3d proxy = Eigen::Vector3d::Zero();
  Eigen::Vector3d tangential = Eigen::Vector3d::Zero();  // friction deflection of the last query
  Eigen::Vector3d last_normal = Eigen::Vector3d::UnitZ();  // geometric normal at the proxy, last query
  // paper_plane trail (ring buffer)
  std::vector<Eigen::Vector3d> trail;
  int trail_n = 0, trail_head = 0;

  /// FCL broad + narrow phase for a sphere of radius R at c; fills candidates and contacts.
  size_t gather(const Eigen::Vector3d& c, double R, std::vector<RawContact>& contacts, bool& truncated) {
    sphere->radius = R;
    sphere->computeLocalAABB();
    object->setTranslation(fcl::Vector3d(c.x(), c.y(), c.z()));
    object->computeAABB();
    result.clear();
    fcl::collide(s->object.get(), object.get(), request, result);
    const size_t n = result.numContacts();
    truncated = n >= request.num_max_contacts;
    candidates.clear();
    contacts.clear();
    for (size_t i = 0; i < n; ++i) {
      const auto& k = result.getContact(i);
      if (k.b1 < 0 || static_cast<size_t>(k.b1) >= s->mesh.triangles.size()) continue;
      candidates.push_back(k.b1);
      RawContact rc;
      rc.position = Eigen::Vector3d(k.pos.x(), k.pos.y(), k.pos.z());
      rc.normal = Eigen::Vector3d(k.normal.x(), k.normal.y(), k.normal.z());
      rc.depth = -k.penetration_depth;
      rc.triangle = k.b1;
      rc.part = s->mesh.part.empty() ? 0 : s->mesh.part[k.b1];
      contacts.push_back(rc);
    }
    return candidates.size();
  }

  /// The proxy's gather: every triangle within R of c, walking FCL's OBB tree with an exact
  /// sphere–box test and an exact sphere–triangle test. FCL's own collide() bounds the sphere
  /// by a box (a 2R cube reaches √3·R) and tests every leaf in it: on a 1 mm mesh that is
  /// ~15× more triangles than touch the sphere, ~200 µs per query at 100k triangles.
  size_t gather_sphere(const Eigen::Vector3d& c, double R, bool& truncated) {
    candidates.clear();
    truncated = false;
    const auto& bvh = *s->bvh;
    int stack[256];
    int top = 0;
    stack[top++] = 0;
    const double R2 = R * R;
    while (top > 0) {
      const auto& node = bvh.getBV(stack[--top]);
      const fcl::OBBd& b = node.bv;
      const Eigen::Vector3d d = b.axis.transpose() * (c - b.To);
      const Eigen::Vector3d q = d.cwiseMax(-b.extent).cwiseMin(b.extent);
      if ((d - q).squaredNorm() > R2) continue;
      if (node.isLeaf()) {
        // A superset is enough (the sweep and nearest() are exact): the leaf's box passed;
        // the triangle's bounding sphere must reach the query sphere too.
        const int t = node.primitiveId();
        const Eigen::Vector4d& bs = s->bound[t];
        if ((bs.head<3>() - c).squaredNorm() > (R + bs(3)) * (R + bs(3))) continue;
        if (candidates.size() == candidates.capacity()) {
          truncated = true;  // (never grow on the loop)
          break;
        }
        candidates.push_back(t);
      } else if (top + 2 <= 256) {
        stack[top++] = node.leftChild();
        stack[top++] = node.rightChild();
      } else {
        truncated = true;
      }
    }
    return candidates.size();
  }

  Nearest nearest(const Eigen::Vector3d& p) const {
    Nearest best;
    for (int t : candidates) {
      const Eigen::Vector3i& f = s->mesh.triangles[t];
      int feature = 6;
      const Eigen::Vector3d cp =
          closest_on_triangle(p, s->mesh.vertices[f(0)], s->mesh.vertices[f(1)], s->mesh.vertices[f(2)], feature);
      const double d = (p - cp).norm();
      if (d < best.distance) best = Nearest{d, cp, t, feature};
    }
    return best;
  }

  Eigen::Vector3d pseudonormal(const Nearest& n) const {
    const Eigen::Vector3i& f = s->mesh.triangles[n.triangle];
    if (n.feature == 6) return s->face_normal[n.triangle];
    if (n.feature < 3) return s->vertex_normal[f(n.feature)];
    return s->edge_normal[n.triangle][n.feature - 3];
  }

  /// Force-shading normal at the nearest point, or the rounded geometric normal across creases.
  Eigen::Vector3d shaded(const Nearest& n, const Eigen::Vector3d& geometric) const {
    const int t = n.triangle;
    const Eigen::Vector3i& f = s->mesh.triangles[t];
    if (n.feature < 3 && !s->vertex_smooth[f(n.feature)]) return geometric;
    if (n.feature >= 3 && n.feature < 6 && !s->edge_smooth[t][n.feature - 3]) return geometric;
    const auto& V = s->mesh.vertices;
    const Eigen::Vector3d w = barycentric(n.point, V[f(0)], V[f(1)], V[f(2)]).cwiseMax(0.0);
    const auto& N = s->corner_normal[t];
    const Eigen::Vector3d sum = w(0) * N[0] + w(1) * N[1] + w(2) * N[2];
    return sum.norm() > 1e-12 ? Eigen::Vector3d(sum.normalized()) : geometric;
  }

  /// Earliest t in [0, 1] at which a sphere of radius r moving from c0 by d touches a
  /// candidate triangle (face, edge or vertex; faces are two-sided); > 1 if none.
  double sweep(const Eigen::Vector3d& c0, const Eigen::Vector3d& d, double r, Eigen::Vector3d& touch) const {
    double best = 2.0;
    const auto& V = s->mesh.vertices;
    const double dd = d.dot(d);
    for (int t : candidates) {
      // Cull: the segment never comes within r of the triangle's bounding sphere.
      const Eigen::Vector4d& b = s->bound[t];
      const Eigen::Vector3d w = b.head<3>() - c0;
      const double along = dd > 0 ? std::clamp(w.dot(d) / dd, 0.0, 1.0) : 0.0;
      if ((w - along * d).squaredNorm() > (r + b(3)) * (r + b(3))) continue;
      const Eigen::Vector3i& f = s->mesh.triangles[t];
      const Eigen::Vector3d& a = V[f(0)];
      const Eigen::Vector3d& n = s->face_normal[t];
      // Face: the sphere's leading point reaches the plane inside the triangle.
      const double s0 = n.dot(c0 - a), dn = n.dot(d);
      const double side = s0 >= 0 ? 1.0 : -1.0;
      if (side * dn < 0) {
        const double h = std::abs(s0);
        // Approaching the plane: the leading point reaches it at tf; already overlapping the
        // plane (h < r, only by rounding): touching now if the centre projects inside.
        const double tf = h >= r ? (h - r) / (-side * dn) : 0.0;
        if (tf < best) {
          const Eigen::Vector3d q = h >= r ? Eigen::Vector3d(c0 + tf * d - side * r * n) : Eigen::Vector3d(c0 - s0 * n);
          if (barycentric(q, a, V[f(1)], V[f(2)]).minCoeff() >= -1e-12) {
            best = tf;
            touch = q;
          }
        }
      }
      // Edges: the swept centre enters the capsule of radius r around the edge.
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d& p0 = V[f(k)];
        const Eigen::Vector3d e = V[f((k + 1) % 3)] - p0, m = c0 - p0;
        const double ee = e.dot(e), ed = e.dot(d), em = e.dot(m);
        const double A = ee * dd - ed * ed, B = 2 * (ee * m.dot(d) - ed * em), C = ee * m.dot(m) - em * em - r * r * ee;
        const double te = entry_time(A, B, C);
        if (te < best) {
          const double u = (em + te * ed) / ee;
          if (u >= 0 && u <= 1) {
            best = te;
            touch = p0 + u * e;
          }
        }
        // Vertex k.
        const double tv = entry_time(dd, 2 * m.dot(d), m.dot(m) - r * r);
        if (tv < best) {
          best = tv;
          touch = p0;
        }
      }
    }
    return best;
  }

  void clear_trail() { trail_n = trail_head = 0; }
  void push_trail(const Eigen::Vector3d& p, double spacing) {
    const int cap = static_cast<int>(trail.size());
    if (trail_n > 0) {
      const Eigen::Vector3d& last = trail[(trail_head + cap - 1) % cap];
      if ((p - last).norm() < spacing) return;
    }
    trail[trail_head] = p;
    trail_head = (trail_head + 1) % cap;
    trail_n = std::min(trail_n + 1, cap);
  }
};

SprQuery::SprQuery(const SceneModel& scene, double radius, Strategy strategy, size_t max_contacts)
    : SprQuery(scene, [&] {
        SprOptions o;
        o.radius = radius;
        o.strategy = strategy;
        o.max_contacts = max_contacts;
        return o;
      }()) {}

SprQuery::SprQuery(const SceneModel& scene, const SprOptions& options)
    : scene_(scene), options_(options), impl_(std::make_unique<SprQueryImpl>()) {
  if (!(options.radius > 0) || !std::isfinite(options.radius)) throw std::invalid_argument("SPR radius must be > 0");
  if (options.max_contacts < 1) throw std::invalid_argument("SPR max_contacts must be >= 1");
  if (!(options.friction >= 0) || !std::isfinite(options.friction)) throw std::invalid_argument("SPR friction must be >= 0");
  if (options.plane_points < 3) throw std::invalid_argument("paper_plane needs plane_points >= 3");
  SprQueryImpl& q = *impl_;
  q.s = &scene.impl();
  q.sphere = std::make_shared<fcl::Sphered>(options.radius);
  q.object = std::make_unique<fcl::CollisionObjectd>(q.sphere, fcl::Transform3d::Identity());
  // FCL's collide() serves the paper strategies (its contact normals and depths are their
  // input); the proxy walks the BVH itself (gather_sphere) and never calls it.
  q.request = fcl::CollisionRequestd(options.max_contacts, true);
  q.trail.assign(options.plane_points, Eigen::Vector3d::Zero());
  contacts_.reserve(options.max_contacts);
  q.candidates.reserve(options.max_contacts);
  // Grow FCL's contact vector once, here: a sphere around the whole mesh touches every
  // triangle (up to max_contacts); clear() keeps the capacity for later queries.
  if (options.strategy != Strategy::proxy) {
    bool truncated = false;
    q.gather(q.s->centre, q.s->extent + options.radius + 1e-3, contacts_, truncated);
    q.candidates.clear();
    contacts_.clear();
  }
}

SprQuery::~SprQuery() = default;

void SprQuery::reset() {
  impl_->have_proxy = false;
  impl_->proxy_touching = false;
  impl_->clear_trail();
}

void SprQuery::continue_from(const SprQuery& previous) {
  SprQueryImpl& q = *impl_;
  const SprQueryImpl& p = *previous.impl_;
  q.have_proxy = p.have_proxy;
  q.proxy_touching = p.proxy_touching;
  q.last_normal = p.last_normal;
  q.proxy = p.proxy;
  q.recheck = p.have_proxy;
  q.clear_trail();
  for (int i = 0; i < p.trail_n && i < static_cast<int>(q.trail.size()); ++i) {
    const int cap = static_cast<int>(p.trail.size());
    q.push_trail(p.trail[(p.trail_head + cap - p.trail_n + i) % cap], 0.0);
  }
}

const ContactResult& SprQuery::query(const Eigen::Vector3d& p, const Eigen::Vector3d& v) {
  ContactResult& r = result_;
  r = ContactResult{};
  r.proxy = p;
  if (!p.allFinite() || !v.allFinite()) return r;  // no contact from bad numbers
  SprQueryImpl& q = *impl_;
  const double rad = options_.radius;

  if (options_.strategy == Strategy::proxy) {
    if (!q.have_proxy || q.recheck) {
      // First pose: start the proxy at the tip, pushed out if the tip already overlaps. After
      // a scene swap: keep the proxy, pushed out if it overlaps the new surface.
      // A proxy that rested on the old surface rests on the new one (also when that one
      // lies a little lower: then it moves down onto it, instead of the next query settling
      // it over several rounds).
      const bool first = !q.have_proxy;
      const Eigen::Vector3d x0 = first ? p : q.proxy;
      const double settle = !first && q.proxy_touching ? 1e-3 : 0;
      q.have_proxy = true;
      q.recheck = false;
      q.proxy = x0;
      if (q.gather_sphere(x0, rad + settle, r.truncated) > 0) {
        const Nearest n = q.nearest(x0);
        const Eigen::Vector3d dvec = x0 - n.point;
        const bool inside = dvec.dot(q.pseudonormal(n)) < 0;
        if (first || inside || n.distance < rad + settle) {
          const Eigen::Vector3d u = n.distance > 1e-12 ? Eigen::Vector3d((inside ? -1.0 : 1.0) * dvec / n.distance)
                                                       : Eigen::Vector3d(q.pseudonormal(n).normalized());
          q.proxy = n.point + (rad + 1e-7) * u;
        }
      }
    }
    const Eigen::Vector3d previous = q.proxy;
    Eigen::Vector3d x = q.proxy;
    const double L = (p - x).norm();
    const int substeps = std::clamp(static_cast<int>(std::ceil(L / (4 * rad))), 1, 8);
    size_t found = 0;
    for (int k = 0; k < substeps; ++k) {
      const Eigen::Vector3d start = x;
      const Eigen::Vector3d target = x + (p - x) / (substeps - k);
      const Eigen::Vector3d step = target - x;
      const double reach = step.norm();
      // Sliding never takes the proxy farther from where it starts than `reach`; resting on a
      // surface it mostly moves along it. Gather first for the tangential part only (far fewer
      // triangles on fine meshes, and no truncation), and again for the whole reach if the
      // proxy got out of that ball.
      const double full = rad + 2 * reach + 1e-4;
      double R = full;
      if (q.proxy_touching) R = std::min(full, rad + (step - step.dot(q.last_normal) * q.last_normal).norm() + 1e-4);
      for (int attempt = 0; attempt < 2; ++attempt, R = full) {
        x = start;
        double excursion = 0;
        const auto moved = [&] { excursion = std::max(excursion, (x - start).norm()); };
        found = q.gather_sphere(x, R, r.truncated);
        if (found == 0) {
          if (R < full) continue;  // nothing near: the small ball cannot tell, look wider
          x = target;
          break;
        }
        // Rounds: slide on up to three planes tangent where the sphere touched; sliding on a
        // tangent plane of a curved surface lifts the proxy off it (the plane's sag), so start
        // again from there towards the target until it rests touching (or reaches the target).
        for (int round = 0; round < 4; ++round) {
          const Eigen::Vector3d round_start = x;
          Eigen::Vector3d goal = target;
          Eigen::Vector3d planes[3];
          int n_planes = 0;
          for (int pass = 0; pass < 4; ++pass) {
            const Eigen::Vector3d d = goal - x;
            const double len = d.norm();
            if (len < 1e-12) break;
            Eigen::Vector3d touch;
            const double t = q.sweep(x, d, rad, touch);
            if (t > 1) {
              x = goal;
              moved();
              break;
            }
            x += std::max(0.0, t - 1e-7 / len) * d;  // stop just short of the surface
            moved();
            if (n_planes == 3) break;                 // a corner: stay
            const Eigen::Vector3d dn = x - touch;
            planes[n_planes++] = dn.norm() > 1e-12 ? Eigen::Vector3d(dn.normalized()) : Eigen::Vector3d(-d.normalized());
            // Slide: the goal projected on the constraint planes (Zilles & Salisbury).
            const auto onto = [&](const Eigen::Vector3d& g, const Eigen::Vector3d& m) {
              const double s = (g - x).dot(m);
              return s < 0 ? Eigen::Vector3d(g - s * m) : g;
            };
            if (n_planes == 1) {
              goal = onto(goal, planes[0]);
            } else if (n_planes == 2) {
              const Eigen::Vector3d g2 = onto(goal, planes[1]);
              if ((g2 - x).dot(planes[0]) >= -1e-12) {
                goal = g2;
              } else {
                const Eigen::Vector3d line = planes[0].cross(planes[1]);
                goal = line.norm() > 1e-9 ? Eigen::Vector3d(x + (goal - x).dot(line.normalized()) * line.normalized()) : g2;
              }
            } else {
              goal = x;
            }
          }
          if (n_planes == 0 || (x - target).norm() < 1e-12) break;  // reached the target freely
          // Resting on the surface, or lifted by less than 10 µm (a tangent plane's sag: the
          // straight settle below puts it back): done. Only big lifts need another round.
          if (q.nearest(x).distance <= rad + 1e-5) break;
          if ((x - round_start).norm() < 1e-9) break;                // stuck: nothing to gain
        }
        // Still lifted off (rounds that cycle between two creased features): go straight
        // towards the target until the first touch, so the proxy always rests on the surface.
        const Eigen::Vector3d d = target - x;
        const double len = d.norm();
        if (len > 1e-12 && q.nearest(x).distance > rad + 2e-6) {
          Eigen::Vector3d touch;
          const double t = q.sweep(x, d, rad, touch);
          x = t > 1 ? target : Eigen::Vector3d(x + std::max(0.0, t - 1e-7 / len) * d);
          moved();
        }

        if (excursion + rad + 1e-5 <= R || R >= full) break;
      }
    }
    // Contact at the proxy: the last gather covered every point within r of where the proxy
    // can be, so its candidates hold the proxy's contacts; report those within r + 20 µm.
    contacts_.clear();
    for (int t : q.candidates) {
      const Eigen::Vector3i& f = q.s->mesh.triangles[t];
      int feature = 6;
      const Eigen::Vector3d cp = closest_on_triangle(x, q.s->mesh.vertices[f(0)], q.s->mesh.vertices[f(1)],
                                                     q.s->mesh.vertices[f(2)], feature);
      const double d = (x - cp).norm();
      if (d > rad + 2e-5) continue;
      RawContact rc;
      rc.position = cp;
      rc.normal = d > 1e-12 ? Eigen::Vector3d((x - cp) / d) : q.s->face_normal[t];
      rc.depth = rad - d;
      rc.triangle = t;
      rc.part = q.s->mesh.part.empty() ? 0 : q.s->mesh.part[t];
      contacts_.push_back(rc);
    }
    r.contacts = contacts_.size();
    Nearest n = q.nearest(x);
    q.proxy = x;
    if (n.triangle < 0 || n.distance > rad + 2e-5) {
      q.proxy_touching = false;
      r.proxy = x;
      return r;
    }
    Eigen::Vector3d n_geom = (x - n.point) / std::max(n.distance, 1e-12);
    if (options_.friction > 0 && q.proxy_touching) {
      // Stick while the tip is inside the friction cone around the previous proxy.
      const double depth_n = (x - p).dot(n_geom);
      Eigen::Vector3d w = previous - x;
      w -= w.dot(n_geom) * n_geom;
      const double limit = options_.friction * std::max(depth_n, 0.0);
      const double wn = w.norm();
      if (wn > 1e-12) {
        x += wn <= limit ? w : Eigen::Vector3d(w * (limit / wn));
        q.proxy = x;
        n = q.nearest(x);
        n_geom = (x - n.point) / std::max(n.distance, 1e-12);
      }
    }
    Eigen::Vector3d normal = options_.force_shading ? q.shaded(n, n_geom) : n_geom;
    double depth = (x - p).dot(normal);
    // With friction the proxy lags the tip along the surface: that offset is the friction
    // force's deflection, added to Algorithm 1's normal one below.
    q.tangential = options_.friction > 0 ? Eigen::Vector3d((x - p) - (x - p).dot(n_geom) * n_geom)
                                         : Eigen::Vector3d::Zero();
    // Held by two or three constraints (a concave corner, e.g. the organ against the rib), the
    // proxy is pushed off by all of them and x − p is their combination; projected on the
    // nearest contact's normal it flipped between the two as the nearest one changed (depth
    // 1.26 ↔ 1.91 mm from one query to the next in a sensed scene). On one smooth constraint
    // x − p lies along its normal (the proxy is the closest free point), so there shading
    // applies; off it by more than 10°, the god-object's spring x − p itself is the contact.
    const Eigen::Vector3d spring = (x - p) - q.tangential;
    if (spring.norm() > 1e-9 && spring.dot(n_geom) < std::cos(10 * M_PI / 180) * spring.norm()) {
      normal = spring.normalized();
      depth = spring.norm();
    }
    q.proxy_touching = true;
    q.last_normal = n_geom;
    r.proxy = x;
    r.surface_point = n.point;
    if (depth > 0) {
      r.in_contact = true;
      r.normal = normal;
      r.depth = depth;
    }
  } else {
    r.contacts = q.gather(p, rad, contacts_, r.truncated);
    if (r.contacts == 0) {
      q.clear_trail();
      return r;
    }
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double deepest = 0;
    for (const RawContact& c : contacts_) {
      sum += c.normal;
      deepest = std::max(deepest, c.depth);
    }
    const Eigen::Vector3d n_avg = sum.norm() > 1e-12 ? Eigen::Vector3d(sum.normalized()) : Eigen::Vector3d::Zero();
    if (options_.strategy == Strategy::paper_average) {
      if (n_avg.isZero()) return r;
      r.normal = n_avg;
      r.depth = deepest;
      r.in_contact = deepest > 0;
      r.surface_point = p - (rad - deepest) * n_avg;
    } else {
      const Nearest n = q.nearest(p);
      if (n.triangle < 0) return r;
      const Eigen::Vector3d dvec = p - n.point;
      const bool inside = dvec.dot(q.pseudonormal(n)) < 0;
      if (options_.strategy == Strategy::nearest) {
        r.normal = n.distance > 1e-12 ? Eigen::Vector3d((inside ? -1.0 : 1.0) * dvec / n.distance)
                                      : Eigen::Vector3d(q.pseudonormal(n).normalized());
        r.depth = inside ? rad + n.distance : rad - n.distance;
      } else {  // paper_plane
        q.push_trail(n.point, options_.plane_spacing);
        Eigen::Vector3d normal = n_avg;
        if (q.trail_n >= 2) {
          Eigen::Vector3d mean = Eigen::Vector3d::Zero();
          for (int i = 0; i < q.trail_n; ++i) mean += q.trail[i];
          mean /= q.trail_n;
          Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
          for (int i = 0; i < q.trail_n; ++i) cov += (q.trail[i] - mean) * (q.trail[i] - mean).transpose();
          cov /= q.trail_n;
          const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
          const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
          const double s2 = options_.plane_spacing * options_.plane_spacing;
          if (lambda(2) >= s2 / 4 && !n_avg.isZero()) {
            if (q.trail_n >= 3 && lambda(1) >= 0.04 * lambda(2)) {
              normal = eig.eigenvectors().col(0);  // the grown plane's normal
            } else {
              const Eigen::Vector3d t = eig.eigenvectors().col(2);  // a line so far: n ⟂ the contact's velocity
              const Eigen::Vector3d m = n_avg - n_avg.dot(t) * t;
              if (m.norm() > 1e-9) normal = m.normalized();
            }
          }
        }
        if (normal.isZero()) return r;
        if (normal.dot(n_avg) < 0) normal = -normal;  // eq. (20): the side the SPR centre is on
        r.normal = normal;
        r.depth = rad - normal.dot(p - n.point);
      }
      r.surface_point = n.point;
      r.in_contact = r.depth > 0;
      if (!r.in_contact) q.clear_trail();
    }
  }
  if (r.in_contact) {
    r.deflection = r.depth * r.normal;
    r.velocity = r.normal.dot(v) * r.normal;
    if (options_.strategy != Strategy::proxy) r.proxy = p + r.deflection;
    else r.deflection += q.tangential;
  } else {
    r.normal.setZero();
    r.depth = 0;
  }
  return r;
}

}  // namespace palpate::collision
