#include <palpate/spr_collision.hpp>

#include <fcl/fcl.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <utility>

namespace palpate::collision {

Strategy parse_strategy(const std::string& name) {
  if (name == "paper_average") return Strategy::paper_average;
  if (name == "nearest") return Strategy::nearest;
  throw std::invalid_argument("unknown contact strategy '" + name + "' (expected paper_average or nearest)");
}

const char* to_string(Strategy s) { return s == Strategy::nearest ? "nearest" : "paper_average"; }

MeshReport validate(TriangleMesh& m) {
  MeshReport r;
  if (m.vertices.empty() || m.triangles.empty()) throw MeshError("mesh: no vertices or no triangles");
  for (size_t i = 0; i < m.vertices.size(); ++i)
    if (!m.vertices[i].allFinite()) throw MeshError("mesh: vertex " + std::to_string(i) + " is not finite");
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(m.triangles.size());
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
  }
  if (kept.empty()) throw MeshError("mesh: every triangle is degenerate");
  m.triangles.swap(kept);
  return r;
}

struct SceneModelImpl {
  TriangleMesh mesh;
  MeshReport report;
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> bvh;
  std::unique_ptr<fcl::CollisionObjectd> object;
  std::vector<Eigen::Vector3d> face_normal;    // unit
  std::vector<Eigen::Vector3d> vertex_normal;  // angle-weighted pseudonormals
  std::map<std::pair<int, int>, Eigen::Vector3d> edge_normal;  // sum of the two faces' normals
};

SceneModel::SceneModel(TriangleMesh mesh) : impl_(std::make_unique<SceneModelImpl>()) {
  SceneModelImpl& s = *impl_;
  s.report = validate(mesh);
  s.mesh = std::move(mesh);
  const auto& V = s.mesh.vertices;
  std::vector<fcl::Vector3d> verts(V.begin(), V.end());
  std::vector<fcl::Triangle> tris;
  tris.reserve(s.mesh.triangles.size());
  s.vertex_normal.assign(V.size(), Eigen::Vector3d::Zero());
  for (const auto& f : s.mesh.triangles) {
    tris.emplace_back(f(0), f(1), f(2));
    const Eigen::Vector3d n = (V[f(1)] - V[f(0)]).cross(V[f(2)] - V[f(0)]).normalized();
    s.face_normal.push_back(n);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = (V[f((k + 1) % 3)] - V[f(k)]).normalized();
      const Eigen::Vector3d b = (V[f((k + 2) % 3)] - V[f(k)]).normalized();
      s.vertex_normal[f(k)] += std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * n;  // angle-weighted
      const int i = f(k), j = f((k + 1) % 3);
      // (Eigen vectors are not zero-initialised: start the sum explicitly.)
      s.edge_normal.try_emplace({std::min(i, j), std::max(i, j)}, Eigen::Vector3d::Zero()).first->second += n;
    }
  }
  s.bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  s.bvh->beginModel();
  s.bvh->addSubModel(verts, tris);
  s.bvh->endModel();
  s.object = std::make_unique<fcl::CollisionObjectd>(s.bvh, fcl::Transform3d::Identity());
}

SceneModel::~SceneModel() = default;
const TriangleMesh& SceneModel::mesh() const { return impl_->mesh; }
const MeshReport& SceneModel::report() const { return impl_->report; }

struct SprQueryImpl {
  std::shared_ptr<fcl::Sphered> sphere;
  std::unique_ptr<fcl::CollisionObjectd> object;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
};

SprQuery::SprQuery(const SceneModel& scene, double radius, Strategy strategy, size_t max_contacts)
    : scene_(scene), radius_(radius), strategy_(strategy), impl_(std::make_unique<SprQueryImpl>()) {
  if (!(radius > 0) || !std::isfinite(radius)) throw std::invalid_argument("SPR radius must be > 0");
  impl_->sphere = std::make_shared<fcl::Sphered>(radius);
  impl_->object = std::make_unique<fcl::CollisionObjectd>(impl_->sphere, fcl::Transform3d::Identity());
  impl_->request = fcl::CollisionRequestd(max_contacts, true);
}

SprQuery::~SprQuery() = default;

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
}  // namespace

const ContactResult& SprQuery::query(const Eigen::Vector3d& p, const Eigen::Vector3d& v) {
  ContactResult& r = result_;
  r = ContactResult{};
  if (!p.allFinite() || !v.allFinite()) return r;  // no contact from bad numbers
  SprQueryImpl& q = *impl_;
  const SceneModelImpl& s = scene_.impl();
  q.object->setTranslation(fcl::Vector3d(p.x(), p.y(), p.z()));
  q.object->computeAABB();
  q.result.clear();
  fcl::collide(s.object.get(), q.object.get(), q.request, q.result);
  r.contacts = q.result.numContacts();
  if (r.contacts == 0) return r;
  if (strategy_ == Strategy::paper_average) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double deepest = 0;
    for (size_t i = 0; i < r.contacts; ++i) {
      const auto& c = q.result.getContact(i);
      sum += Eigen::Vector3d(c.normal.x(), c.normal.y(), c.normal.z());
      deepest = std::max(deepest, -c.penetration_depth);
    }
    if (sum.norm() < 1e-12) return r;
    r.normal = sum.normalized();
    r.depth = deepest;
    r.in_contact = deepest > 0;
  } else {
    // The nearest point over every touched triangle, and its feature's pseudonormal.
    double best = INFINITY;
    Eigen::Vector3d best_point = Eigen::Vector3d::Zero(), best_pseudo = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < r.contacts; ++i) {
      const int t = q.result.getContact(i).b1;
      if (t < 0 || static_cast<size_t>(t) >= s.mesh.triangles.size()) continue;
      const Eigen::Vector3i& f = s.mesh.triangles[t];
      int feature = 6;
      const Eigen::Vector3d cp = closest_on_triangle(p, s.mesh.vertices[f(0)], s.mesh.vertices[f(1)], s.mesh.vertices[f(2)], feature);
      const double d = (p - cp).norm();
      if (d < best) {
        best = d;
        best_point = cp;
        if (feature == 6) best_pseudo = s.face_normal[t];
        else if (feature < 3) best_pseudo = s.vertex_normal[f(feature)];
        else {
          const int i0 = f(feature - 3), i1 = f((feature - 2) % 3);
          best_pseudo = s.edge_normal.at({std::min(i0, i1), std::max(i0, i1)});
        }
      }
    }
    if (!std::isfinite(best)) return r;
    const Eigen::Vector3d d = p - best_point;
    const bool inside = d.dot(best_pseudo) < 0;
    r.normal = best > 1e-12 ? Eigen::Vector3d((inside ? -1.0 : 1.0) * d / best) : best_pseudo.normalized();
    r.depth = inside ? radius_ + best : radius_ - best;
    r.surface_point = best_point;
    r.in_contact = r.depth > 0;
  }
  if (r.in_contact) {
    r.deflection = r.depth * r.normal;
    r.velocity = r.normal.dot(v) * r.normal;
  }
  return r;
}

}  // namespace palpate::collision
