// The contact strategies behind SprQuery, one interface, chosen once at construction.
#pragma once

#include "query_data.hpp"

#include <memory>

namespace palpate::collision {

class ContactStrategy {
 public:
  virtual ~ContactStrategy() = default;
  /// One query at the tool tip T (finite). `r` arrives reset with r.p_SoP_S = p_SoT_S; the
  /// strategy sets in_contact, n_S, depth, p_SoC_S, p_SoP_S, contacts, truncated, and in
  /// deflection_S what it adds to depth · n_S (the proxy's friction lag). Fills data.contacts.
  /// No allocation.
  virtual void query(const Eigen::Vector3d& p_SoT_S, QueryData& data, ContactResult& r) = 0;
  /// Forget the history (proxy position, trail).
  virtual void reset() = 0;
  /// Take over the history of the same strategy with the same options on another scene.
  virtual void continue_from(const ContactStrategy& previous) = 0;
};

std::unique_ptr<ContactStrategy> make_proxy_strategy(const SprOptions& options);
std::unique_ptr<ContactStrategy> make_paper_average_strategy(const SprOptions& options);
std::unique_ptr<ContactStrategy> make_paper_plane_strategy(const SprOptions& options);
std::unique_ptr<ContactStrategy> make_nearest_strategy(const SprOptions& options);

}  // namespace palpate::collision
