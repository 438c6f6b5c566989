// The strategies on FCL's contacts of the SPR at the tool tip: the paper's two (Algorithm 1's
// average, section 3.3's grown plane) and the nearest surface point.
#include "contact_strategy.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <vector>

namespace palpate::collision {

namespace {

/// FCL's contacts of the SPR at the tip; their normals' normalised sum (zero if it
/// vanishes) and the deepest penetration. Returns false when nothing touches.
bool gather_average(const Eigen::Vector3d& p_SoT_S, double radius, QueryData& data, ContactResult& r,
                    Eigen::Vector3d& n_average_S, double& deepest) {
  r.contacts = data.gather(p_SoT_S, radius, r.truncated);
  if (r.contacts == 0) return false;
  Eigen::Vector3d sum_S = Eigen::Vector3d::Zero();
  deepest = 0;
  for (const RawContact& c : data.contacts) {
    sum_S += c.n_S;
    deepest = std::max(deepest, c.depth);
  }
  n_average_S = sum_S.norm() > 1e-12 ? Eigen::Vector3d(sum_S.normalized()) : Eigen::Vector3d::Zero();
  return true;
}

/// In contact: the SPR centre the strategy's δx points to.
void place_proxy(const Eigen::Vector3d& p_SoT_S, ContactResult& r) {
  if (r.in_contact) r.p_SoP_S = p_SoT_S + r.depth * r.n_S;
}

class PaperAverage final : public ContactStrategy {
 public:
  explicit PaperAverage(const SprOptions& o) : radius_(o.radius) {}
  void query(const Eigen::Vector3d& p_SoT_S, QueryData& data, ContactResult& r) override {
    Eigen::Vector3d n_average_S;
    double deepest = 0;
    if (!gather_average(p_SoT_S, radius_, data, r, n_average_S, deepest) || n_average_S.isZero()) return;
    r.n_S = n_average_S;
    r.depth = deepest;
    r.in_contact = deepest > 0;
    r.p_SoC_S = p_SoT_S - (radius_ - deepest) * n_average_S;
    place_proxy(p_SoT_S, r);
  }
  void reset() override {}
  void continue_from(const ContactStrategy&) override {}

 private:
  const double radius_;
};

class NearestPoint final : public ContactStrategy {
 public:
  explicit NearestPoint(const SprOptions& o) : radius_(o.radius) {}
  void query(const Eigen::Vector3d& p_SoT_S, QueryData& data, ContactResult& r) override {
    r.contacts = data.gather(p_SoT_S, radius_, r.truncated);
    if (r.contacts == 0) return;
    const Nearest n = data.nearest(p_SoT_S);
    if (n.triangle < 0) return;
    const Eigen::Vector3d p_NT_S = p_SoT_S - n.p_SoN_S;
    const bool inside = p_NT_S.dot(data.pseudonormal(n)) < 0;
    r.n_S = n.distance > 1e-12 ? Eigen::Vector3d((inside ? -1.0 : 1.0) * p_NT_S / n.distance)
                               : Eigen::Vector3d(data.pseudonormal(n).normalized());
    r.depth = inside ? radius_ + n.distance : radius_ - n.distance;
    r.p_SoC_S = n.p_SoN_S;
    r.in_contact = r.depth > 0;
    place_proxy(p_SoT_S, r);
  }
  void reset() override {}
  void continue_from(const ContactStrategy&) override {}

 private:
  const double radius_;
};

class PaperPlane final : public ContactStrategy {
 public:
  explicit PaperPlane(const SprOptions& o)
      : radius_(o.radius), spacing_(o.plane_spacing), trail_(static_cast<size_t>(o.plane_points), Eigen::Vector3d::Zero()) {}

  void query(const Eigen::Vector3d& p_SoT_S, QueryData& data, ContactResult& r) override {
    Eigen::Vector3d n_average_S;
    double deepest = 0;
    if (!gather_average(p_SoT_S, radius_, data, r, n_average_S, deepest)) {
      clear_trail();
      return;
    }
    const Nearest n = data.nearest(p_SoT_S);
    if (n.triangle < 0) return;
    push_trail(n.p_SoN_S);
    Eigen::Vector3d n_S = plane_normal(n_average_S);
    if (n_S.isZero()) return;
    if (n_S.dot(n_average_S) < 0) n_S = -n_S;  // eq. (20): the side the SPR centre is on
    r.n_S = n_S;
    r.depth = radius_ - n_S.dot(p_SoT_S - n.p_SoN_S);
    r.p_SoC_S = n.p_SoN_S;
    r.in_contact = r.depth > 0;
    if (!r.in_contact) clear_trail();
    place_proxy(p_SoT_S, r);
  }

  void reset() override { clear_trail(); }

  void continue_from(const ContactStrategy& previous) override {
    const auto& p = static_cast<const PaperPlane&>(previous);
    clear_trail();
    const int capacity = static_cast<int>(p.trail_.size());
    for (int i = 0; i < p.trail_n_ && i < static_cast<int>(trail_.size()); ++i)
      push_trail(p.trail_[(p.trail_head_ + capacity - p.trail_n_ + i) % capacity], 0.0);
  }

 private:
  /// The grown plane's normal; while the trail is still a line, the average normal with the
  /// trail's direction removed (n ⟂ the contact's velocity, eq. 19); else the average.
  Eigen::Vector3d plane_normal(const Eigen::Vector3d& n_average_S) const {
    if (trail_n_ < 2) return n_average_S;
    Eigen::Vector3d mean_S = Eigen::Vector3d::Zero();
    for (int i = 0; i < trail_n_; ++i) mean_S += trail_[i];
    mean_S /= trail_n_;
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (int i = 0; i < trail_n_; ++i) covariance += (trail_[i] - mean_S) * (trail_[i] - mean_S).transpose();
    covariance /= trail_n_;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
    const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
    if (lambda(2) < spacing_ * spacing_ / 4 || n_average_S.isZero()) return n_average_S;
    if (trail_n_ >= 3 && lambda(1) >= 0.04 * lambda(2)) return eig.eigenvectors().col(0);
    const Eigen::Vector3d along_S = eig.eigenvectors().col(2);
    const Eigen::Vector3d across_S = n_average_S - n_average_S.dot(along_S) * along_S;
    return across_S.norm() > 1e-9 ? Eigen::Vector3d(across_S.normalized()) : n_average_S;
  }

  void clear_trail() { trail_n_ = trail_head_ = 0; }
  void push_trail(const Eigen::Vector3d& p_SoC_S) { push_trail(p_SoC_S, spacing_); }
  void push_trail(const Eigen::Vector3d& p_SoC_S, double spacing) {
    const int capacity = static_cast<int>(trail_.size());
    if (trail_n_ > 0 && (p_SoC_S - trail_[(trail_head_ + capacity - 1) % capacity]).norm() < spacing) return;
    trail_[trail_head_] = p_SoC_S;
    trail_head_ = (trail_head_ + 1) % capacity;
    trail_n_ = std::min(trail_n_ + 1, capacity);
  }

  const double radius_, spacing_;
  std::vector<Eigen::Vector3d> trail_;  // the contact points left behind (ring buffer)
  int trail_n_ = 0, trail_head_ = 0;
};

}  // namespace

std::unique_ptr<ContactStrategy> make_paper_average_strategy(const SprOptions& o) { return std::make_unique<PaperAverage>(o); }
std::unique_ptr<ContactStrategy> make_paper_plane_strategy(const SprOptions& o) { return std::make_unique<PaperPlane>(o); }
std::unique_ptr<ContactStrategy> make_nearest_strategy(const SprOptions& o) { return std::make_unique<NearestPoint>(o); }

}  // namespace palpate::collision
