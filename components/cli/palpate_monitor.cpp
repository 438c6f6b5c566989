// palpate_monitor: watches a running closed loop over DDS (any vendor, any host on the
// domain), prints live figures twice a second and, with --out, records a run folder.
//
//   palpate_monitor [--out DIR] [--duration S] [--from-first] [--backend B] [--domain N] [--qos FILE] [--quiet]
//   (`--help` lists them with their defaults)
//
// --from-first: the duration counts from the first ContactState received (waiting up to 60 s
// for it), so a graph that is slow to start still gets its full recording.
//
// Subscribes /palpate/contact (ContactState), /palpate/haptic_wrench (WrenchStamped),
// /palpate/status (ComponentStatus) and /palpate/scene (Scene, transient local). The run
// folder gets contact.csv, wrench.csv, status.csv (every status sample), scene_<id>.obj (in
// the PSM base frame) and summary.txt; the loop latency in the summary is mtm_control's
// (MTM sample → teleop → PSM → contact → effort command, from stamps).
#include <palpate/base/data_path.hpp>
#include <palpate/dds/qos.hpp>
#include <palpate/dds/subscription.hpp>
#include <palpate/msgs.hpp>
#include <palpate/framework/pose_msgs.hpp>

#include <palpate/base/command_line.hpp>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

using namespace palpate;

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

using ContactState = palpate_msgs::msg::dds_::ContactState_;
using Wrench = geometry_msgs::msg::dds_::WrenchStamped_;
using Status = palpate_msgs::msg::dds_::ComponentStatus_;
using SceneMesh = palpate_msgs::msg::dds_::SceneMesh_;
using Scene = palpate_msgs::msg::dds_::Scene_;

double stamp_s(const builtin_interfaces::msg::dds_::Time_& t) { return t.sec() + t.nanosec() * 1e-9; }
double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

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


double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}
}  // namespace

int main(int argc, char** argv) {
  std::string out_dir, backend, qos_file;
  double duration = 0;
  int domain = -1;
  bool quiet = false, from_first = false;
  CLI::App app{"palpate_monitor: live figures of a running closed loop over DDS, and with --out a run folder"};
  app.option_defaults()->always_capture_default();
  app.add_option("--out", out_dir, "record a run folder here (contact/wrench/status CSV, scene OBJ, summary)");
  app.add_option("--duration", duration, "stop after this many seconds (0: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  app.add_flag("--from-first", from_first, "count the duration from the first ContactState (waiting up to 60 s)");
  app.add_option("--backend", backend, "DDS vendor: fastdds | cyclonedds (default: $PALPATE_DDS_BACKEND, else fastdds)");
  app.add_option("--domain", domain, "DDS domain id (default: $PALPATE_DOMAIN_ID, else 0)")->check(CLI::Range(-1, 232));
  app.add_option("--qos", qos_file, "QoS file (default: config/qos.yaml in the data directory)");
  app.add_flag("--quiet", quiet, "no live figures");
  if (const auto status = palpate::parse_command_line(app, argc, argv)) return *status;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    dds::ParticipantOptions o = dds::options_from_env();
    if (!backend.empty()) o.backend = dds::parse_backend(backend);
    if (domain >= 0) o.domain_id = domain;
    o.name = "palpate_monitor";
    const dds::QosConfig qos = dds::QosConfig::load_file(
        qos_file.empty() ? data_dir() + "/config/qos.yaml" : resolve_data_path(qos_file));
    auto p = dds::Participant::create(o);
    std::mutex m;
    std::vector<ContactRow> contacts;
    std::vector<WrenchRow> wrenches;
    std::vector<StatusRow> statuses;
    contacts.reserve(100000);
    wrenches.reserve(100000);
    std::string strategy;
    dds::Subscription<ContactState> cs(*p, "/palpate/contact", qos.for_topic("/palpate/contact", "loop"),
                                       [&](const ContactState& c, const dds::SampleInfo&) {
                                         ContactRow r{now_s(), stamp_s(c.header().stamp()), c.in_contact(), {}, {}, {}, {},
                                                      c.penetration_depth(), c.contacts_total()};
                                         const auto put = [](double* d, double x, double y, double z) { d[0] = x, d[1] = y, d[2] = z; };
                                         put(r.tip, c.tool_tip().x(), c.tool_tip().y(), c.tool_tip().z());
                                         put(r.proxy, c.proxy().x(), c.proxy().y(), c.proxy().z());
                                         put(r.normal, c.normal().x(), c.normal().y(), c.normal().z());
                                         put(r.deflection, c.deflection().x(), c.deflection().y(), c.deflection().z());
                                         std::lock_guard<std::mutex> l(m);
                                         if (strategy.empty()) strategy = c.strategy();
                                         contacts.push_back(r);
                                       });
    dds::Subscription<Wrench> ws(*p, "/palpate/haptic_wrench", qos.for_topic("/palpate/haptic_wrench", "loop"),
                                 [&](const Wrench& w, const dds::SampleInfo&) {
                                   const auto& f = w.wrench().force();
                                   std::lock_guard<std::mutex> l(m);
                                   wrenches.push_back({now_s(), stamp_s(w.header().stamp()), {f.x(), f.y(), f.z()}});
                                 });
    dds::Subscription<Status> ss(*p, "/palpate/status", qos.for_topic("/palpate/status", "status"),
                                 [&](const Status& s, const dds::SampleInfo&) {
                                   std::lock_guard<std::mutex> l(m);
                                   statuses.push_back({now_s(), s.name(), s.state(), s.last_error(), s.rate_measured_hz(),
                                                       s.latency_median_s(), s.latency_p99_s(), s.cycles(), s.deadline_misses()});
                                 });
    // The newest Scene is the whole scene (parts missing from it were removed): read at the end.
    dds::Subscription<Scene> scene_sub(*p, "/palpate/scene", qos.for_topic("/palpate/scene", "scene"));
    double t0 = now_s();
    if (from_first) {
      while (!g_stop && now_s() - t0 < 60) {
        {
          std::lock_guard<std::mutex> l(m);
          if (!contacts.empty()) break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      t0 = now_s();
    }
    size_t last_contacts = 0;
    double last_t = t0;
    while (!g_stop && (duration <= 0 || now_s() - t0 < duration)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      if (quiet) continue;
      std::lock_guard<std::mutex> l(m);
      const double t = now_s();
      const double rate = (contacts.size() - last_contacts) / (t - last_t);
      last_contacts = contacts.size();
      last_t = t;
      char line[256];
      if (contacts.empty()) {
        std::snprintf(line, sizeof line, "t %5.1f s  waiting for /palpate/contact", t - t0);
      } else {
        const ContactRow& c = contacts.back();
        double F = 0;
        if (!wrenches.empty()) {
          const auto& w = wrenches.back();
          F = std::sqrt(w.f[0] * w.f[0] + w.f[1] * w.f[1] + w.f[2] * w.f[2]);
        }
        double med = NAN, p99 = NAN;
        for (auto it = statuses.rbegin(); it != statuses.rend(); ++it)
          if (it->name == "mtm_control") {
            med = it->lat_med, p99 = it->lat_p99;
            break;
          }
        std::snprintf(line, sizeof line,
                      "t %5.1f s  contact %6.0f Hz  %-10s depth %5.2f mm  |F| %5.2f N  tip (%6.1f %6.1f %6.1f) mm  "
                      "loop latency %.2f / %.2f ms (median / p99)",
                      t - t0, rate, c.in_contact ? "IN CONTACT" : "free", c.depth * 1e3, F, c.tip[0] * 1e3,
                      c.tip[1] * 1e3, c.tip[2] * 1e3, med * 1e3, p99 * 1e3);
      }
      std::cout << line << std::endl;
    }
    std::lock_guard<std::mutex> l(m);
    // Summary figures.
    size_t in = 0;
    double max_depth = 0, max_F = 0;
    for (const auto& c : contacts) {
      in += c.in_contact;
      max_depth = std::max(max_depth, c.depth);
    }
    for (const auto& w : wrenches) max_F = std::max(max_F, std::sqrt(w.f[0] * w.f[0] + w.f[1] * w.f[1] + w.f[2] * w.f[2]));
    std::vector<double> contact_age;  // MTM sample → contact received here (same host clock)
    for (const auto& c : contacts) contact_age.push_back(c.t_rx - c.t_stamp);
    std::vector<double> med, p99;
    for (const auto& s : statuses)
      if (s.name == "mtm_control" && s.lat_med > 0) med.push_back(s.lat_med), p99.push_back(s.lat_p99);
    const double span = contacts.empty() ? 0 : contacts.back().t_rx - contacts.front().t_rx;
    char summary[1024];
    std::snprintf(summary, sizeof summary,
                  "strategy: %s\ncontact samples: %zu over %.1f s (%.0f Hz)\nin contact: %.1f %% of samples\n"
                  "max penetration: %.2f mm\nmax haptic force |F_M|: %.2f N\n"
                  "MTM sample -> contact at the monitor: median %.2f ms, p99 %.2f ms\n"
                  "loop latency (MTM sample -> teleop -> PSM -> contact -> effort command, mtm_control status "
                  "windows): median %.2f ms, p99 %.2f ms (median of %zu windows; worst window p99 %.2f ms)\n",
                  strategy.c_str(), contacts.size(), span, span > 0 ? contacts.size() / span : 0.0,
                  contacts.empty() ? 0.0 : 100.0 * in / contacts.size(), max_depth * 1e3, max_F,
                  percentile(contact_age, 0.5) * 1e3, percentile(contact_age, 0.99) * 1e3, percentile(med, 0.5) * 1e3,
                  percentile(p99, 0.5) * 1e3, med.size(), p99.empty() ? NAN : *std::max_element(p99.begin(), p99.end()) * 1e3);
    std::cout << "== summary\n" << summary;
    if (!out_dir.empty()) {
      std::filesystem::create_directories(out_dir);
      std::ofstream(out_dir + "/summary.txt") << summary;
      std::ofstream c(out_dir + "/contact.csv");
      c << "t_rx_s,t_stamp_s,in_contact,tip_x,tip_y,tip_z,proxy_x,proxy_y,proxy_z,n_x,n_y,n_z,dx_x,dx_y,dx_z,depth,contacts\n";
      c << std::fixed << std::setprecision(6);
      for (const auto& r : contacts)
        c << r.t_rx << ',' << r.t_stamp << ',' << r.in_contact << ',' << r.tip[0] << ',' << r.tip[1] << ',' << r.tip[2]
          << ',' << r.proxy[0] << ',' << r.proxy[1] << ',' << r.proxy[2] << ',' << r.normal[0] << ',' << r.normal[1]
          << ',' << r.normal[2] << ',' << r.deflection[0] << ',' << r.deflection[1] << ',' << r.deflection[2] << ','
          << r.depth << ',' << r.contacts << '\n';
      std::ofstream w(out_dir + "/wrench.csv");
      w << "t_rx_s,t_stamp_s,f_x,f_y,f_z\n";
      w << std::fixed << std::setprecision(6);
      for (const auto& r : wrenches) w << r.t_rx << ',' << r.t_stamp << ',' << r.f[0] << ',' << r.f[1] << ',' << r.f[2] << '\n';
      std::ofstream s(out_dir + "/status.csv");
      s << "t_rx_s,name,state,rate_hz,cycles,deadline_misses,latency_median_s,latency_p99_s,last_error\n";
      s << std::fixed << std::setprecision(6);
      for (const auto& r : statuses)
        s << r.t_rx << ',' << r.name << ',' << r.state << ',' << r.rate << ',' << r.cycles << ',' << r.misses << ','
          << r.lat_med << ',' << r.lat_p99 << ",\"" << r.last_error << "\"\n";
      const dds::Latest<Scene> scene = scene_sub.latest();
      const std::vector<SceneMesh> no_meshes;
      const std::vector<SceneMesh>& meshes = scene.sample ? scene.sample->meshes() : no_meshes;
      for (const SceneMesh& mesh : meshes) {
        Eigen::Isometry3d X_SK = Eigen::Isometry3d::Identity();
        if (!from_msg(mesh.pose(), X_SK)) continue;  // a malformed pose: nothing to place
        std::ofstream f(out_dir + "/scene_" + mesh.id() + ".obj");
        f << "# " << mesh.id() << " in " << mesh.header().frame_id() << " (m), recorded from /palpate/scene\n";
        for (const auto& v : mesh.mesh().vertices()) {
          const Eigen::Vector3d p_S = X_SK * get_xyz(v);
          f << "v " << p_S.x() << ' ' << p_S.y() << ' ' << p_S.z() << '\n';
        }
        for (const auto& tri : mesh.mesh().triangles())
          f << "f " << tri.vertex_indices()[0] + 1 << ' ' << tri.vertex_indices()[1] + 1 << ' ' << tri.vertex_indices()[2] + 1 << '\n';
      }
      std::cout << "recorded " << contacts.size() << " contact and " << wrenches.size() << " wrench samples, "
                << meshes.size() << " scene mesh(es) in " << out_dir << "\n";
    }
    return contacts.empty() ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "palpate_monitor: error: " << e.what() << "\n";
    return 2;
  }
}
