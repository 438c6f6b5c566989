// What palpate_monitor keeps of a closed-loop run and writes to its run folder, fed either
// live from DDS (receive time = now) or from an MCAP recording (receive time = the
// recorder's log time): the same rows, so the same summary and CSV either way.
#pragma once

#include <palpate/msgs.hpp>

#include <optional>
#include <string>
#include <vector>

namespace palpate::monitor {

using ContactState = palpate_msgs::msg::dds_::ContactState_;
using Wrench = geometry_msgs::msg::dds_::WrenchStamped_;
using Status = palpate_msgs::msg::dds_::ComponentStatus_;
using Scene = palpate_msgs::msg::dds_::Scene_;

struct ContactRow {
  double t_rx, t_stamp;
  bool in_contact;
  double tip[3], proxy[3], normal[3], deflection[3], depth;
  uint32_t contacts;
};
struct WrenchRow {
  double t_rx, t_stamp, f[3];
};
struct StatusRow {
  double t_rx;
  std::string name, state, last_error;
  double rate, lat_med, lat_p99;
  uint64_t cycles, misses;
};

/// Not thread-safe: the live monitor holds its mutex around each call.
class RunRecord {
 public:
  RunRecord();
  void add_contact(const ContactState& c, double t_rx_s);
  void add_wrench(const Wrench& w, double t_rx_s);
  void add_status(const Status& s, double t_rx_s);
  /// The newest Scene is the whole scene (parts missing from it were removed).
  void set_scene(const Scene& scene) { scene_ = scene; }

  const std::vector<ContactRow>& contacts() const { return contacts_; }
  const std::vector<WrenchRow>& wrenches() const { return wrenches_; }
  const std::vector<StatusRow>& statuses() const { return statuses_; }
  /// One line of live figures (the newest contact, force and mtm_control latency).
  std::string live_line(double t_s, double contact_rate_hz) const;
  /// summary.txt's text.
  std::string summary() const;
  /// summary.txt, contact.csv, wrench.csv, status.csv, scene_<id>.obj; returns the meshes written.
  size_t write_folder(const std::string& out_dir) const;

 private:
  std::vector<ContactRow> contacts_;
  std::vector<WrenchRow> wrenches_;
  std::vector<StatusRow> statuses_;
  std::string strategy_;
  std::optional<Scene> scene_;
};

}  // namespace palpate::monitor
