#include <palpate/collision/shaft_query.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace palpate::collision {

Eigen::Matrix3d shaft_lever(const Eigen::Vector3d& p_SoW_S, double r_m) {
  const double L = p_SoW_S.norm();
  const Eigen::Vector3d u = p_SoW_S / L;
  const Eigen::Matrix3d axial = u * u.transpose();
  return axial + (r_m / L) * (Eigen::Matrix3d::Identity() - axial);
}

namespace {
void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("shaft: " + what);
}
}  // namespace

ShaftQuery::ShaftQuery(const SceneModel& scene, const ShaftOptions& o) : options_(o) {
  check(o.spheres >= 0 && o.spheres <= 64, "spheres must be 0..64, got " + std::to_string(o.spheres));
  check(std::isfinite(o.radius) && o.radius > 0 && o.radius <= 0.05, "radius must be in (0, 0.05] m");
  check(std::isfinite(o.spacing) && o.spacing > 0 && o.spacing <= 0.1, "spacing must be in (0, 0.1] m");
  check(std::isfinite(o.from_wrist) && o.from_wrist >= 0 && o.from_wrist <= 0.3, "from_wrist must be in [0, 0.3] m");
  queries_.reserve(o.spheres);
  for (int k = 0; k < o.spheres; ++k)
    queries_.push_back(std::make_unique<SprQuery>(scene, o.radius, Strategy::nearest, o.max_contacts));
  spheres_.resize(o.spheres);
}

ShaftQuery::~ShaftQuery() = default;

const ShaftResult& ShaftQuery::query(const Eigen::Vector3d& p_SoW_S, const Eigen::Vector3d& v_T_S) {
  result_ = ShaftResult();
  const double L = p_SoW_S.norm();
  // A wrist at the RCM (the tool retracted into its cannula) has no shaft inside.
  const bool inside = std::isfinite(L) && L > options_.from_wrist && v_T_S.allFinite();
  const Eigen::Vector3d u = inside ? Eigen::Vector3d(p_SoW_S / L) : Eigen::Vector3d::Zero();
  for (size_t k = 0; k < spheres_.size(); ++k) {
    ShaftSphere& s = spheres_[k];
    s = ShaftSphere();
    s.r = L - (options_.from_wrist + options_.spacing * double(k));
    if (!inside || s.r <= 0) continue;  // past the RCM: outside the patient
    s.active = true;
    s.p_SoK_S = s.r * u;
    const Eigen::Matrix3d J = shaft_lever(p_SoW_S, s.r);
    const ContactResult& c = queries_[k]->query(s.p_SoK_S, J * v_T_S);
    if (!c.in_contact) continue;
    s.in_contact = true;
    s.deflection_S = c.deflection_S;
    s.depth = c.depth;
    ++result_.touching;
    result_.deflection_at_tip_S += J * c.deflection_S;
    result_.velocity_at_tip_S += J * c.velocity_S;
    if (c.depth > result_.depth) {
      result_.depth = c.depth;
      result_.deepest = int(k);
    }
  }
  result_.in_contact = result_.touching > 0;
  return result_;
}

}  // namespace palpate::collision
