#include "monitor_record.hpp"

#include <palpate/framework/pose_msgs.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>

namespace palpate::monitor {

namespace {
double stamp_s(const builtin_interfaces::msg::dds_::Time_& t) { return t.sec() + t.nanosec() * 1e-9; }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

double norm3(const double* f) { return std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]); }

/// A mesh id as a file name: ids come from the wire or from a recording, so nothing in them
/// may name another directory ('/', "..") — anything but [A-Za-z0-9_.-] becomes '_'.
std::string file_safe(const std::string& id) {
  std::string out = id.empty() ? "unnamed" : id;
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) c = '_';
  if (out.find_first_not_of('.') == std::string::npos) out = "_" + out;  // ".", ".."
  return out;
}
}  // namespace

RunRecord::RunRecord() {
  contacts_.reserve(100000);
  wrenches_.reserve(100000);
}

void RunRecord::add_contact(const ContactState& c, double t_rx_s) {
  ContactRow r{t_rx_s, stamp_s(c.header().stamp()), c.in_contact(), {}, {}, {}, {}, c.penetration_depth(),
               c.contacts_total()};
  const auto put = [](double* d, const auto& v) { d[0] = v.x(), d[1] = v.y(), d[2] = v.z(); };
  put(r.tip, c.tool_tip());
  put(r.proxy, c.proxy());
  put(r.normal, c.normal());
  put(r.deflection, c.deflection());
  if (strategy_.empty()) strategy_ = c.strategy();
  contacts_.push_back(r);
}

void RunRecord::add_wrench(const Wrench& w, double t_rx_s) {
  const auto& f = w.wrench().force();
  wrenches_.push_back({t_rx_s, stamp_s(w.header().stamp()), {f.x(), f.y(), f.z()}});
}

void RunRecord::add_status(const Status& s, double t_rx_s) {
  statuses_.push_back({t_rx_s, s.name(), s.state(), s.last_error(), s.rate_measured_hz(), s.latency_median_s(),
                       s.latency_p99_s(), s.cycles(), s.deadline_misses()});
}

std::string RunRecord::live_line(double t_s, double rate_hz) const {
  char line[256];
  if (contacts_.empty()) {
    std::snprintf(line, sizeof line, "t %5.1f s  waiting for /palpate/contact", t_s);
    return line;
  }
  const ContactRow& c = contacts_.back();
  const double F = wrenches_.empty() ? 0 : norm3(wrenches_.back().f);
  double med = NAN, p99 = NAN;
  for (auto it = statuses_.rbegin(); it != statuses_.rend(); ++it)
    if (it->name == "mtm_control") {
      med = it->lat_med, p99 = it->lat_p99;
      break;
    }
  std::snprintf(line, sizeof line,
                "t %5.1f s  contact %6.0f Hz  %-10s depth %5.2f mm  |F| %5.2f N  tip (%6.1f %6.1f %6.1f) mm  "
                "loop latency %.2f / %.2f ms (median / p99)",
                t_s, rate_hz, c.in_contact ? "IN CONTACT" : "free", c.depth * 1e3, F, c.tip[0] * 1e3, c.tip[1] * 1e3,
                c.tip[2] * 1e3, med * 1e3, p99 * 1e3);
  return line;
}

std::string RunRecord::summary() const {
  size_t in = 0;
  double max_depth = 0, max_F = 0;
  for (const auto& c : contacts_) {
    in += c.in_contact;
    max_depth = std::max(max_depth, c.depth);
  }
  for (const auto& w : wrenches_) max_F = std::max(max_F, norm3(w.f));
  std::vector<double> contact_age;  // MTM sample → contact received here (same host clock)
  for (const auto& c : contacts_) contact_age.push_back(c.t_rx - c.t_stamp);
  std::vector<double> med, p99;
  for (const auto& s : statuses_)
    if (s.name == "mtm_control" && s.lat_med > 0) med.push_back(s.lat_med), p99.push_back(s.lat_p99);
  const double span = contacts_.empty() ? 0 : contacts_.back().t_rx - contacts_.front().t_rx;
  char summary[1024];
  std::snprintf(summary, sizeof summary,
                "strategy: %s\ncontact samples: %zu over %.1f s (%.0f Hz)\nin contact: %.1f %% of samples\n"
                "max penetration: %.2f mm\nmax haptic force |F_M|: %.2f N\n"
                "MTM sample -> contact at the monitor: median %.2f ms, p99 %.2f ms\n"
                "loop latency (MTM sample -> teleop -> PSM -> contact -> effort command, mtm_control status "
                "windows): median %.2f ms, p99 %.2f ms (median of %zu windows; worst window p99 %.2f ms)\n",
                strategy_.c_str(), contacts_.size(), span, span > 0 ? contacts_.size() / span : 0.0,
                contacts_.empty() ? 0.0 : 100.0 * in / contacts_.size(), max_depth * 1e3, max_F,
                percentile(contact_age, 0.5) * 1e3, percentile(contact_age, 0.99) * 1e3, percentile(med, 0.5) * 1e3,
                percentile(p99, 0.5) * 1e3, med.size(), p99.empty() ? NAN : *std::max_element(p99.begin(), p99.end()) * 1e3);
  return summary;
}

size_t RunRecord::write_folder(const std::string& out_dir) const {
  std::filesystem::create_directories(out_dir);
  std::ofstream(out_dir + "/summary.txt") << summary();
  std::ofstream c(out_dir + "/contact.csv");
  c << "t_rx_s,t_stamp_s,in_contact,tip_x,tip_y,tip_z,proxy_x,proxy_y,proxy_z,n_x,n_y,n_z,dx_x,dx_y,dx_z,depth,contacts\n";
  c << std::fixed << std::setprecision(6);
  for (const auto& r : contacts_)
    c << r.t_rx << ',' << r.t_stamp << ',' << r.in_contact << ',' << r.tip[0] << ',' << r.tip[1] << ',' << r.tip[2]
      << ',' << r.proxy[0] << ',' << r.proxy[1] << ',' << r.proxy[2] << ',' << r.normal[0] << ',' << r.normal[1] << ','
      << r.normal[2] << ',' << r.deflection[0] << ',' << r.deflection[1] << ',' << r.deflection[2] << ',' << r.depth
      << ',' << r.contacts << '\n';
  std::ofstream w(out_dir + "/wrench.csv");
  w << "t_rx_s,t_stamp_s,f_x,f_y,f_z\n";
  w << std::fixed << std::setprecision(6);
  for (const auto& r : wrenches_) w << r.t_rx << ',' << r.t_stamp << ',' << r.f[0] << ',' << r.f[1] << ',' << r.f[2] << '\n';
  std::ofstream s(out_dir + "/status.csv");
  s << "t_rx_s,name,state,rate_hz,cycles,deadline_misses,latency_median_s,latency_p99_s,last_error\n";
  s << std::fixed << std::setprecision(6);
  for (const auto& r : statuses_)
    s << r.t_rx << ',' << r.name << ',' << r.state << ',' << r.rate << ',' << r.cycles << ',' << r.misses << ','
      << r.lat_med << ',' << r.lat_p99 << ",\"" << r.last_error << "\"\n";
  if (!scene_) return 0;
  size_t written = 0;
  for (const auto& mesh : scene_->meshes()) {
    Eigen::Isometry3d X_SK = Eigen::Isometry3d::Identity();
    if (!from_msg(mesh.pose(), X_SK)) continue;  // a malformed pose: nothing to place
    std::ofstream f(out_dir + "/scene_" + file_safe(mesh.id()) + ".obj");
    f << "# " << mesh.id() << " in " << mesh.header().frame_id() << " (m), recorded from /palpate/scene\n";
    for (const auto& v : mesh.mesh().vertices()) {
      const Eigen::Vector3d p_S = X_SK * get_xyz(v);
      f << "v " << p_S.x() << ' ' << p_S.y() << ' ' << p_S.z() << '\n';
    }
    for (const auto& tri : mesh.mesh().triangles())
      f << "f " << tri.vertex_indices()[0] + 1 << ' ' << tri.vertex_indices()[1] + 1 << ' ' << tri.vertex_indices()[2] + 1
        << '\n';
    ++written;
  }
  return written;
}

}  // namespace palpate::monitor
