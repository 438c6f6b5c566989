#include <palpate/collision/spr_query.hpp>

#include "contact_strategy.hpp"

#include <cmath>
#include <stdexcept>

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

namespace {
const SprOptions& checked(const SprOptions& o) {
  if (!(o.radius > 0) || !std::isfinite(o.radius)) throw std::invalid_argument("SPR radius must be > 0");
  if (o.max_contacts < 1) throw std::invalid_argument("SPR max_contacts must be >= 1");
  if (!(o.friction >= 0) || !std::isfinite(o.friction)) throw std::invalid_argument("SPR friction must be >= 0");
  if (o.plane_points < 3) throw std::invalid_argument("paper_plane needs plane_points >= 3");
  return o;
}

std::unique_ptr<ContactStrategy> make_strategy(const SprOptions& o) {
  switch (o.strategy) {
    case Strategy::paper_average: return make_paper_average_strategy(o);
    case Strategy::paper_plane: return make_paper_plane_strategy(o);
    case Strategy::nearest: return make_nearest_strategy(o);
    case Strategy::proxy: return make_proxy_strategy(o);
  }
  throw std::invalid_argument("unknown contact strategy");
}
}  // namespace

SprQuery::SprQuery(const SceneModel& scene, double radius, Strategy strategy, size_t max_contacts)
    : SprQuery(scene, [&] {
        SprOptions o;
        o.radius = radius;
        o.strategy = strategy;
        o.max_contacts = max_contacts;
        return o;
      }()) {}

SprQuery::SprQuery(const SceneModel& scene, const SprOptions& options)
    : options_(checked(options)),
      data_(std::make_unique<QueryData>(scene.impl(), options_)),
      strategy_(make_strategy(options_)) {}

SprQuery::~SprQuery() = default;

const std::vector<RawContact>& SprQuery::contacts() const { return data_->contacts; }

void SprQuery::reset() { strategy_->reset(); }

void SprQuery::continue_from(const SprQuery& previous) {
  if (previous.options_.strategy == options_.strategy) strategy_->continue_from(*previous.strategy_);
  else strategy_->reset();
}

const ContactResult& SprQuery::query(const Eigen::Vector3d& p_SoT_S, const Eigen::Vector3d& v_T_S) {
  ContactResult& r = result_;
  r = ContactResult{};
  r.p_SoP_S = p_SoT_S;
  if (!p_SoT_S.allFinite() || !v_T_S.allFinite()) return r;  // no contact from bad numbers
  strategy_->query(p_SoT_S, *data_, r);
  if (r.in_contact) {
    r.deflection_S += r.depth * r.n_S;
    r.velocity_S = r.n_S.dot(v_T_S) * r.n_S;
  } else {
    r.n_S.setZero();
    r.depth = 0;
    r.deflection_S.setZero();
  }
  return r;
}

}  // namespace palpate::collision
