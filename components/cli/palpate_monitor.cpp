// palpate_monitor: watches a running closed loop over DDS (any vendor, any host on the
// domain), prints live figures twice a second and, with --out, records a run folder; or
// makes the same run folder from a recording (--from run.mcap, as `palpate bag record` or
// ./bringup/demo write it).
//
//   palpate_monitor [--out DIR] [--duration S] [--from-first] [--backend B] [--domain N] [--qos FILE] [--quiet]
//                   [--pair MTML_PSM2 [--controller mtm_control_l]] [--realtime PRIORITY]
//   palpate_monitor --from FILE.mcap [--out DIR] [--duration S] [--from-first] [--pair ..]
//   (`--help` lists them with their defaults)
//
// --from-first: the duration counts from the first ContactState received (waiting up to 60 s
// for it), so a graph that is slow to start still gets its full recording.
//
// Subscribes /palpate/contact (ContactState), /palpate/haptic_wrench (WrenchStamped),
// /palpate/status (ComponentStatus), /palpate/scene (Scene, transient local) and the MTM's
// /<mtm>/measured_cp and /<mtm>/measured_js (--mtm, default MTMR). The run folder gets
// contact.csv, wrench.csv, status.csv (every status sample), handle.csv (the handle position
// in the MTM base), effort.csv (the efforts the arm applies), felt.csv (a simulated hand's felt
// force, /<mtm>/sim/hand_wrench), scene_<id>.obj (in the PSM base
// frame) and summary.txt, the CSV rows written as they arrive; the loop latency in the summary is mtm_control's
// (MTM sample → teleop → PSM → contact → effort command, from stamps). From a recording, a
// row's receive time is the recorder's log time. --pair: one pair of a two-pair graph
// (tools/closed_loop_graph.py --arms 2): its /palpate/<pair>/contact, haptic_wrench and scene,
// and its MTM (the name before '_'); one monitor per pair.
//
// --realtime PRIORITY: the monitor at SCHED_FIFO PRIORITY (its DDS threads inherit it, as a
// graph process's do with the graph's `realtime:`). Beside a real-time loop an observer at the
// default policy only runs when the loop's processes sleep; secured (every sample decrypted and
// its MAC checked) it fell seconds behind, and its status record with it (docs/security.md). A
// priority below the loop's keeps it current without delaying the loop.
#include "monitor_record.hpp"

#include <palpate/bag/mcap_reader.hpp>
#include <palpate/base/data_path.hpp>
#include <palpate/dds/qos.hpp>
#include <palpate/dds/subscription.hpp>
#include <palpate/framework/realtime.hpp>
#include <palpate/msgs.hpp>

#include <palpate/base/command_line.hpp>

#include <chrono>
#include <csignal>
#include <iostream>
#include <mutex>
#include <thread>

using namespace palpate;

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

using monitor::ContactState;
using monitor::Scene;
using monitor::Status;
using monitor::Wrench;

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// The run folder from a recording: the same rows the live monitor would have kept.
/// The topics one monitor follows: one pair's (its prefix) and the shared status.
struct Topics {
  std::string contact, wrench, scene, status = "/palpate/status";
  explicit Topics(const std::string& pair) {
    const std::string prefix = pair.empty() ? "/palpate/" : "/palpate/" + pair + "/";
    contact = prefix + "contact";
    wrench = prefix + "haptic_wrench";
    scene = prefix + "scene";
  }
};

int from_recording(const std::string& path, const std::string& out_dir, double duration, bool from_first,
                   const std::string& mtm, const Topics& topics, const std::string& controller) {
  bag::McapReader reader(path);
  monitor::RunRecord record(out_dir, controller);
  ContactState contact;
  Wrench wrench;
  Status status;
  Scene scene;
  monitor::PoseStamped handle;
  monitor::JointState arm;
  const std::string handle_topic = "/" + mtm + "/measured_cp", arm_topic = "/" + mtm + "/measured_js",
                    felt_topic = "/" + mtm + "/sim/hand_wrench";
  Wrench felt;
  bool have_scene = false;
  double t0 = -1;
  const auto decode = [](const bag::MessageView& m, auto& sample) {
    using T = std::decay_t<decltype(sample)>;
    return dds::type_support<T>().deserialize(m.data, m.length, &sample);
  };
  uint64_t malformed = 0;
  const bag::ReadStatus st = reader.read(
      [&](const bag::MessageView& m) {
        const auto ch = reader.channels().find(m.channel_id);
        if (ch == reader.channels().end()) return;
        const std::string& topic = ch->second.topic;
        const double t = m.log_time_ns * 1e-9;
        if (t0 < 0 && (!from_first || topic == topics.contact)) t0 = t;
        if (duration > 0 && t0 >= 0 && t - t0 >= duration) return;
        if (topic == topics.contact) {
          if (decode(m, contact)) record.add_contact(contact, t); else ++malformed;
        } else if (topic == topics.wrench) {
          if (decode(m, wrench)) record.add_wrench(wrench, t); else ++malformed;
        } else if (topic == topics.status) {
          if (decode(m, status)) record.add_status(status, t); else ++malformed;
        } else if (topic == topics.scene) {
          if (decode(m, scene)) have_scene = true; else ++malformed;
        } else if (topic == handle_topic) {
          if (decode(m, handle)) record.add_handle(handle, t); else ++malformed;
        } else if (topic == arm_topic) {
          if (decode(m, arm)) record.add_arm_state(arm, t); else ++malformed;
        } else if (topic == felt_topic) {
          if (decode(m, felt)) record.add_felt(felt, t); else ++malformed;
        }
      },
      /*tolerant=*/true);
  if (!st.complete && st.error)
    std::cerr << "palpate_monitor: " << path << ": read up to byte " << st.stopped_at_offset << ": " << st.error->what()
              << "\n";
  if (malformed) std::cerr << "palpate_monitor: " << malformed << " recorded messages did not deserialize\n";
  if (have_scene) record.set_scene(scene);
  std::cout << "== summary (from " << path << ")\n" << record.summary();
  if (!out_dir.empty()) {
    const size_t meshes = record.finish();
    std::cout << "wrote " << record.contact_count() << " contact and " << record.wrench_count()
              << " wrench samples, " << meshes << " scene mesh(es) to " << out_dir << "\n";
  }
  return record.contact_count() == 0 ? 1 : 0;
}
}  // namespace

int main(int argc, char** argv) {
  std::string out_dir, backend, qos_file, from_file, mtm, pair, controller = "mtm_control";
  double duration = 0;
  int domain = -1, realtime_priority = 0;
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
  app.add_option("--from", from_file, "make the run folder from this MCAP recording instead of live DDS");
  app.add_option("--mtm", mtm, "CRTK namespace of the master arm whose handle and efforts are recorded "
                              "(default: the pair's MTM, else MTMR)");
  app.add_option("--pair", pair, "one pair of a two-pair graph (MTMR_PSM1, MTML_PSM2): its /palpate/<pair>/ topics");
  app.add_option("--realtime", realtime_priority, "SCHED_FIFO priority of the monitor (0: the default policy); "
                 "below the loop's processes")->check(CLI::Range(0, 98));
  app.add_option("--controller", controller, "the MtmControl instance whose status latency is the loop latency");
  if (const auto status = palpate::parse_command_line(app, argc, argv)) return *status;
  if (!pair.empty()) {
    const size_t cut = pair.find('_');
    if (cut == 0 || cut == std::string::npos || cut + 1 == pair.size() || pair.find('/') != std::string::npos) {
      std::cerr << "palpate_monitor: error: --pair '" << pair << "' is not <MTM>_<PSM> (e.g. MTML_PSM2)\n";
      return 2;
    }
    if (mtm.empty()) mtm = pair.substr(0, cut);
  }
  if (mtm.empty()) mtm = "MTMR";
  const Topics topics(pair);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    if (!from_file.empty() && realtime_priority > 0) {
      std::cerr << "palpate_monitor: error: --realtime is for a live graph, not with --from\n";
      return 2;
    }
    if (!from_file.empty()) return from_recording(from_file, out_dir, duration, from_first, mtm, topics, controller);
    dds::ParticipantOptions o = dds::options_from_env();
    if (!backend.empty()) o.backend = dds::parse_backend(backend);
    if (domain >= 0) o.domain_id = domain;
    o.name = "palpate_monitor";
    if (realtime_priority > 0) {  // before the participant: its threads inherit the policy
      const palpate::RealtimeResult rt = palpate::apply_realtime({realtime_priority, false, {}});
      for (const auto& r : rt.refused) std::cerr << "palpate_monitor: warning: real-time refused: " << r << "\n";
    }
    const dds::QosConfig qos = dds::QosConfig::load_file(
        qos_file.empty() ? data_dir() + "/config/qos.yaml" : resolve_data_path(qos_file));
    auto p = dds::Participant::create(o);
    std::mutex m;
    monitor::RunRecord record(out_dir, controller);
    dds::Subscription<ContactState> cs(*p, topics.contact, qos.for_topic(topics.contact, "loop"),
                                       [&](const ContactState& c, const dds::SampleInfo&) {
                                         std::lock_guard<std::mutex> l(m);
                                         record.add_contact(c, now_s());
                                       });
    dds::Subscription<Wrench> ws(*p, topics.wrench, qos.for_topic(topics.wrench, "loop"),
                                 [&](const Wrench& w, const dds::SampleInfo&) {
                                   std::lock_guard<std::mutex> l(m);
                                   record.add_wrench(w, now_s());
                                 });
    dds::Subscription<Status> ss(*p, topics.status, qos.for_topic(topics.status, "status"),
                                 [&](const Status& s, const dds::SampleInfo&) {
                                   std::lock_guard<std::mutex> l(m);
                                   record.add_status(s, now_s());
                                 });
    dds::Subscription<monitor::PoseStamped> hs(*p, "/" + mtm + "/measured_cp", qos.for_topic("/" + mtm + "/measured_cp", "loop"),
                                               [&](const monitor::PoseStamped& h, const dds::SampleInfo&) {
                                                 std::lock_guard<std::mutex> l(m);
                                                 record.add_handle(h, now_s());
                                               });
    dds::Subscription<monitor::JointState> js(*p, "/" + mtm + "/measured_js", qos.for_topic("/" + mtm + "/measured_js", "loop"),
                                              [&](const monitor::JointState& j, const dds::SampleInfo&) {
                                                std::lock_guard<std::mutex> l(m);
                                                record.add_arm_state(j, now_s());
                                              });
    const std::string felt_topic = "/" + mtm + "/sim/hand_wrench";
    dds::Subscription<Wrench> fs(*p, felt_topic, qos.for_topic(felt_topic, "loop"),
                                 [&](const Wrench& w, const dds::SampleInfo&) {
                                   std::lock_guard<std::mutex> l(m);
                                   record.add_felt(w, now_s());
                                 });
    // The newest Scene is the whole scene (parts missing from it were removed): read at the end.
    dds::Subscription<Scene> scene_sub(*p, topics.scene, qos.for_topic(topics.scene, "scene"));
    double t0 = now_s();
    if (from_first) {
      while (!g_stop && now_s() - t0 < 60) {
        {
          std::lock_guard<std::mutex> l(m);
          if (record.contact_count() > 0) break;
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
      const size_t n = record.contact_count();
      std::cout << record.live_line(t - t0, (n - last_contacts) / (t - last_t), t) << std::endl;
      last_contacts = n;
      last_t = t;
    }
    std::lock_guard<std::mutex> l(m);
    std::cout << "== summary\n" << record.summary();
    if (!out_dir.empty()) {
      if (const dds::Latest<Scene> scene = scene_sub.latest(); scene.sample) record.set_scene(*scene.sample);
      const size_t meshes = record.finish();
      std::cout << "recorded " << record.contact_count() << " contact and " << record.wrench_count()
                << " wrench samples, " << meshes << " scene mesh(es) in " << out_dir << "\n";
    }
    return record.contact_count() == 0 ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "palpate_monitor: error: " << e.what() << "\n";
    return 2;
  }
}
