// palpate_sensing_bench: how long a depth frame takes to become geometry in the haptic loop,
// stage by stage, and what swapping live meshes in does to the contact query.
//
// Part 1, sensor frame → new geometry (issue 5: ≤ 33 ms p95 at 640 × 480). One thread runs
// the path the graph runs, with both DDS hops over loopback (the camera's PointCloud2 to
// perception, perception's SceneMesh to collision; palpate's layer, --backend):
//   cloud hop  → extract (layout check, xyz) → filter (bin, smooth) → mesh (OrganizedFastMesh)
//   → clean (NaN vertices, long edges) → mesh hop (fill + DDS) → geometry (collision's
//   builder: message → part, merge with the file scene, BVH build, or refit when the
//   topology is unchanged, and the query buffers)
// for several bin sizes (bin_px). The camera moves ±breathe_m (1.5 mm) along its axis (a
// breathing surface). Rendering the frame is the sensor's own time: printed, not counted.
//
// Part 2, swaps vs no swaps: a 1 kHz loop thread (absolute deadlines) queries the scene
// while the tip slides over the sensed surface; first without swaps, then with a builder
// thread at nice 10 swapping a new model in at the sensor rate (atomic hand-over, the new
// scene warmed by one query after a contact and swapped in at the next, as the collision
// component does). Prints the query p50/p99 and the deadline misses of both.
//
// usage: palpate_sensing_bench [--quick] [--frames N] [--backend fastdds|cyclonedds] [--domain D]
//                              [--seconds S] [--bins 1,2,4,8] [--adaptive] [--breathe_m A] [--cold]
// (--help explains each and shows its default)
#include <palpate/base/data_path.hpp>
#include <palpate/sensors/depth_camera.hpp>
#include <palpate/dds/participant.hpp>
#include <palpate/dds/subscription.hpp>
#include <palpate/msgs.hpp>
#include <palpate/perception/point_cloud.hpp>
#include <palpate/framework/pose_msgs.hpp>
#include <palpate/collision/mailbox.hpp>
#include <palpate/collision/spr_query.hpp>
#include <palpate/geometry/scene_io.hpp>
#include <palpate/framework/process_settings.hpp>

#include <palpate/base/command_line.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <sstream>
#include <thread>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

using namespace palpate;
using PointCloud2 = sensor_msgs::msg::dds_::PointCloud2_;
using SceneMesh = palpate_msgs::msg::dds_::SceneMesh_;

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

// One DDS hop: publish on one participant, wait for the callback on another.
template <typename T>
class Hop {
 public:
  Hop(dds::Participant& a, dds::Participant& b, const std::string& topic, const dds::QosProfile& q)
      : pub_(a, topic, q), sub_(b, topic, q, [this](const T& m, const dds::SampleInfo&) {
          std::lock_guard<std::mutex> l(mutex_);
          received_ = m;
          ++count_;
          cv_.notify_one();
        }) {}
  bool wait_matched(double timeout_s) {
    const double end = now_s() + timeout_s;
    while (pub_.matched() < 1 && now_s() < end) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return pub_.matched() >= 1;
  }
  /// Publishes and returns the received copy (false on a 2 s timeout: a lost sample).
  bool send(const T& m, T& out) {
    std::unique_lock<std::mutex> l(mutex_);
    const uint64_t before = count_;
    l.unlock();
    pub_.publish(m);
    l.lock();
    if (!cv_.wait_for(l, std::chrono::seconds(2), [&] { return count_ > before; })) return false;
    std::swap(out, received_);
    return true;
  }

 private:
  dds::Publisher<T> pub_;
  dds::Subscription<T> sub_;
  std::mutex mutex_;
  std::condition_variable cv_;
  T received_;
  uint64_t count_ = 0;
};

geometry::ScenePart to_part(const SceneMesh& m, const Eigen::Isometry3d& X_SC) {
  geometry::ScenePart p;
  p.id = m.id();
  p.X_SK = X_SC;
  from_msg(m.mesh(), p.mesh.vertices, p.mesh.triangles);
  return p;
}

struct Built {
  std::unique_ptr<collision::SceneModel> model;
  std::unique_ptr<collision::SprQuery> query;
};

struct Stage {
  const char* name;
  std::vector<double> s;
};
}  // namespace

int main(int argc, char** argv) {
  int frames = 30, domain = 93;
  double seconds = 8;
  std::string backend = "fastdds", bins = "1,2,4,8";
  bool stable = true, warm = true;  // warm: --cold only drops the warmed row's warming
  double breathe_m = 0.0015;
  bool quick = false, adaptive = false, cold = false;
  CLI::App app{"palpate_sensing_bench: depth frame → geometry in the haptic loop per stage; live-mesh swaps vs the query"};
  app.option_defaults()->always_capture_default();
  app.add_flag("--quick", quick, "10 frames and 3 s per query row");
  app.add_option("--frames", frames, "frames per bin size")->check(CLI::Range(2, 100000));
  app.add_option("--seconds", seconds, "seconds per query row")->check(CLI::PositiveNumber);
  app.add_option("--backend", backend, "DDS vendor of both hops")->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--domain", domain, "DDS domain")->check(CLI::Range(0, 232));
  app.add_option("--bins", bins, "bin sizes (bin_px), comma-separated");
  app.add_flag("--adaptive", adaptive, "OrganizedFastMesh's adaptive cut instead of stable_topology's fixed diagonals");
  app.add_flag("--cold", cold, "swap new scenes in without warming them first");
  app.add_option("--breathe_m", breathe_m, "camera motion amplitude along its axis, m");
  if (const auto status = palpate::parse_command_line(app, argc, argv)) return *status;
  if (quick) frames = 10, seconds = 3;
  stable = !adaptive;
  warm = !cold;
  apply_process_settings();  // as the container does for the graph's processes
  const auto file_parts = geometry::load_scene_file(data_dir() + "/config/scenes/default.yaml", data_dir());
  sensors::CameraModel cam;  // 640 × 480, f 525 px: the camera component's default
  sensors::DepthCamera camera(geometry::merge(file_parts), cam, 7);
  // The camera component's default pose: 0.11 m above the organ's top, looking down.
  const Eigen::Isometry3d X_SC = geometry::pose_from_xyz_rpy(Eigen::Vector3d(0, 0, -0.02), Eigen::Vector3d(M_PI, 0, 0));

  dds::ParticipantOptions o;
  o.backend = backend == "fastdds" ? dds::Backend::fast_dds : dds::Backend::cyclone_dds;
  o.domain_id = domain;
  auto camera_side = dds::Participant::create(o);
  auto perception_side = dds::Participant::create(o);
  auto collision_side = dds::Participant::create(o);
  dds::QosProfile reliable = dds::ros2_default();  // one sample at a time: reliable, no loss
  reliable.depth = 1;
  const std::string prefix = "/bench" + std::to_string(getpid());
  Hop<PointCloud2> cloud_hop(*camera_side, *perception_side, prefix + "/points", reliable);
  Hop<SceneMesh> mesh_hop(*perception_side, *collision_side, prefix + "/scene_mesh", reliable);
  if (!cloud_hop.wait_matched(10) || !mesh_hop.wait_matched(10)) {
    std::fprintf(stderr, "palpate_sensing_bench: the loopback DDS endpoints did not match\n");
    return 1;
  }

  std::printf("# palpate_sensing_bench: %d × %d frames, %s, both hops over loopback DDS\n\n", cam.width, cam.height,
              backend.c_str());
  std::printf("| bin_px | triangles | render | cloud hop | extract | filter | mesh | clean | mesh hop | geometry | "
              "refits | total p50 | total p95 | ≤ 33 ms |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  PointCloud2 cloud_msg, cloud_in;
  cloud_msg.header().frame_id("camera");
  perception::set_float32_layout(cloud_msg, {"x", "y", "z"}, cam.width, cam.height);
  std::vector<float> xyz;
  pcl::PointCloud<pcl::PointXYZ> points;
  std::vector<geometry::TriangleMesh> swap_meshes;  // part 2's frames (the largest bin ≤ 4)
  int swap_bin = 0;
  std::stringstream list(bins);
  for (std::string item; std::getline(list, item, ',');) {
    const int bin = std::atoi(item.c_str());
    if (bin < 1 || bin > 16) continue;
    perception::MeshingOptions mo;
    mo.bin_px = bin;
    mo.smooth_px = bin >= 4 ? 1 : 2;  // binning already averages n² pixels
    mo.max_edge_m = 0.01;
    mo.stable_topology = stable;
    const int n_frames = bin == 1 ? std::min(frames, 4) : frames;  // full resolution: seconds per frame
    Stage st[] = {{"render", {}}, {"cloud", {}}, {"extract", {}}, {"filter", {}}, {"mesh", {}},
                  {"clean", {}},  {"hop", {}},   {"geometry", {}}, {"total", {}}};
    std::unique_ptr<collision::SceneModel> current;
    std::vector<int> no_part;
    size_t triangles = 0;
    int refits = 0;
    std::vector<geometry::TriangleMesh> kept;
    // The first frames of a configuration grow the heap and PCL's buffers (page faults):
    // warm-up, not counted.
    const int warmup = bin == 1 ? 1 : 3;
    for (int k = 0; k < n_frames + warmup; ++k) {
      Eigen::Isometry3d X = X_SC;
      X.translation() += X_SC.linear().col(2) * breathe_m * std::sin(2 * M_PI * k / 40.0);
      double t = now_s();
      camera.render(X, xyz);
      st[0].s.push_back(now_s() - t);
      const double t0 = now_s();  // the frame is taken
      std::memcpy(cloud_msg.data().data(), xyz.data(), xyz.size() * sizeof(float));
      if (!cloud_hop.send(cloud_msg, cloud_in)) {
        std::fprintf(stderr, "lost a cloud\n");
        return 1;
      }
      t = now_s();
      st[1].s.push_back(t - t0);
      const perception::CloudView v = perception::view_of(cloud_in);
      perception::extract_xyz(v, perception::check_layout(v), points);
      st[2].s.push_back(now_s() - t);
      perception::StageTimes times;
      const geometry::TriangleMesh mesh = perception::mesh_cloud(points, mo, &times);
      st[3].s.push_back(times.filter_s), st[4].s.push_back(times.mesh_s), st[5].s.push_back(times.clean_s);
      t = now_s();
      SceneMesh out, in;
      out.id("sensed");
      out.header().frame_id("PSM1_base");
      out.pose().orientation().w(1);
      to_msg(mesh.vertices, mesh.triangles, out.mesh());
      if (!mesh_hop.send(out, in)) {
        std::fprintf(stderr, "lost a mesh\n");
        return 1;
      }
      const double t_hop = now_s();
      st[6].s.push_back(t_hop - t);
      // Collision's builder (its scene is the sensed mesh alone, as in the sensed graph);
      // refit when only the vertices moved.
      std::vector<geometry::ScenePart> parts{to_part(in, X_SC)};
      geometry::TriangleMesh merged = geometry::merge(parts);
      Built b;
      if (current && current->same_topology(merged)) {
        b.model = std::make_unique<collision::SceneModel>(*current, std::move(merged.vertices));
        refits += k >= warmup;
      } else {
        b.model = std::make_unique<collision::SceneModel>(std::move(merged));
      }
      b.query = std::make_unique<collision::SprQuery>(*b.model, collision::SprOptions{});
      const double t_end = now_s();
      st[7].s.push_back(t_end - t_hop);
      st[8].s.push_back(t_end - t0);
      triangles = mesh.triangles.size();
      current = std::move(b.model);
      if (bin <= 4 && bin >= swap_bin && kept.size() < 20) kept.push_back(current->mesh());
    }
    for (Stage& stage : st) stage.s.erase(stage.s.begin(), stage.s.begin() + warmup);
    if (bin <= 4 && bin >= swap_bin) swap_bin = bin, swap_meshes = std::move(kept);
    const double p95 = percentile(st[8].s, 0.95);
    std::printf("| %d | %zu |", bin, triangles);
    for (int i = 0; i < 8; ++i) std::printf(" %.1f |", percentile(st[i].s, 0.5) * 1e3);
    std::printf(" %d/%d | %.1f ms | %.1f ms | %s |\n", refits, n_frames, percentile(st[8].s, 0.5) * 1e3, p95 * 1e3,
                p95 <= 0.033 ? "PASS" : "FAIL");
    std::fflush(stdout);
  }
  std::printf("\nStage columns are medians (ms) over the frames (4 at bin 1, after 3 warm-up frames, 1 at bin 1); "
              "total = frame taken → geometry ready to swap in.\n");

  if (swap_meshes.empty()) return 0;
  {  // Refit vs build of the same sensed scene (the builder's two paths), medians of 10.
    const collision::SceneModel first(swap_meshes[0]);
    std::vector<double> build_s, refit_s;
    for (int k = 0; k < 10; ++k) {
      double t = now_s();
      { const collision::SceneModel built(swap_meshes[0]); }
      build_s.push_back(now_s() - t);
      t = now_s();
      { const collision::SceneModel refitted(first, swap_meshes[0].vertices); }
      refit_s.push_back(now_s() - t);
    }
    std::printf("\nThe builder's two paths on the bin_px %d scene (%zu triangles): build %.1f ms, refit %.1f ms "
                "(medians of 10).\n", swap_bin, swap_meshes[0].triangles.size(), percentile(build_s, 0.5) * 1e3,
                percentile(refit_s, 0.5) * 1e3);
  }
  if (swap_meshes.size() < 2) return 0;
  // ---- part 2: the loop with and without swaps ------------------------------------------
  std::printf("\n## The 1 kHz contact query with and without live-mesh swaps (bin_px %d, %zu triangles)\n\n", swap_bin,
              swap_meshes[0].triangles.size());
  std::printf("| swaps | queries | query p50 | query p99 | query max | CPU p99 | deadline misses | swaps done |\n"
              "|---|---|---|---|---|---|---|---|\n");
  // 0, 1: no builder, on two of the sensed frames (two noise realisations: the query's tail
  // depends on the surface it slides on); 2: builds without swapping; 3: builds and swaps,
  // warmed as the collision component does; 4: the same, swapped in cold.
  const char* mode_name[] = {"none (frame 1)", "none (frame 2)", "built, not swapped", "30 Hz, warmed", "30 Hz, cold"};
  for (int mode = 0; mode < 5; ++mode) {
    const bool with_swaps = mode >= 2, swapping = mode >= 3;
    const bool warm_first = warm && mode == 3;
    // The collision component's hand-over: builder → loop through `ready`, the old scene back
    // through `retired` for the builder to free; the loop owns `current` and `staged`.
    collision::Mailbox<Built> ready, retired;
    std::unique_ptr<Built> staged;
    int since = 1 << 30;
    std::vector<double> by_since[4];  // CPU time of queries 0, 1, 2–9, ≥ 10 after a swap
    auto current = std::make_unique<Built>();
    current->model = std::make_unique<collision::SceneModel>(swap_meshes[mode == 1 ? swap_meshes.size() / 2 : 0]);
    current->query = std::make_unique<collision::SprQuery>(*current->model, collision::SprOptions{});
    std::atomic<bool> stop{false};
    std::atomic<int> swaps{0};
    std::thread builder([&] {
      setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
      const collision::SceneModel first(swap_meshes[0]);  // refit source for frames of its topology
      for (size_t k = 1; !stop.load(); ++k) {
        const auto next_frame = std::chrono::steady_clock::now() + std::chrono::microseconds(33333);
        retired.take();  // freed here, on the builder thread
        if (with_swaps) {
          const geometry::TriangleMesh& m = swap_meshes[k % swap_meshes.size()];
          auto b = std::make_unique<Built>();
          if (first.same_topology(m)) b->model = std::make_unique<collision::SceneModel>(first, m.vertices);
          else b->model = std::make_unique<collision::SceneModel>(m);
          b->query = std::make_unique<collision::SprQuery>(*b->model, collision::SprOptions{});
          if (swapping) ready.exchange(std::move(b));  // a superseded scene is freed here too
          swaps.fetch_add(1);
        }
        std::this_thread::sleep_until(next_frame);
      }
    });
    std::vector<double> q, cpu;
    cpu.reserve(static_cast<size_t>(seconds * 1000) + 10);
    q.reserve(static_cast<size_t>(seconds * 1000) + 10);
    int misses = 0;
    timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    const int n = static_cast<int>(seconds * 1000);
    for (int i = 0; i < n; ++i) {
      next.tv_nsec += 1000000;
      if (next.tv_nsec >= 1000000000) next.tv_nsec -= 1000000000, ++next.tv_sec;
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
      const double t = now_s();
      timespec c0, c1;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
      bool swapped = false;
      if (staged) {  // swap in the scene warmed after the previous query, hand the old one back
        swapped = true;
        staged->query->continue_from(*current->query);
        retired.exchange(std::move(current));  // empty: a scene is only staged when it was
        current = std::move(staged);
      }
      // The tip slides across the organ's top, pressing 2 mm into the sensed surface.
      const double phase = 2 * M_PI * i / 2000.0;
      const Eigen::Vector3d p_SoT_S(0.02 * std::sin(phase), 0.01 * std::cos(phase), -0.132 + 0.015 - 0.002);
      current->query->query(p_SoT_S, Eigen::Vector3d::Zero());
      const double done = now_s();
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
      q.push_back(done - t);
      cpu.push_back((c1.tv_sec - c0.tv_sec) + (c1.tv_nsec - c0.tv_nsec) * 1e-9);
      since = swapped ? 0 : since + 1;
      if (swapping) by_since[since == 0 ? 0 : since == 1 ? 1 : since < 10 ? 2 : 3].push_back(cpu.back());
      // As the collision component does, after the contact is out: take a ready scene and
      // warm it with one query at this pose (warm = false: swap in cold at the next pose).
      if (retired.empty() && (staged = ready.take()) && warm_first) {
        staged->query->continue_from(*current->query);
        staged->query->query(p_SoT_S, Eigen::Vector3d::Zero());
      }
      timespec end;
      clock_gettime(CLOCK_MONOTONIC, &end);
      const double late = (end.tv_sec - next.tv_sec) + (end.tv_nsec - next.tv_nsec) * 1e-9;
      if (late > 0.001) ++misses;  // finished after the next period began
    }
    stop.store(true);
    builder.join();
    std::printf("| %s | %zu | %.1f µs | %.1f µs | %.1f µs | %.1f µs | %d | %d |\n", mode_name[mode], q.size(),
                percentile(q, 0.5) * 1e6, percentile(q, 0.99) * 1e6, percentile(q, 1.0) * 1e6,
                percentile(cpu, 0.99) * 1e6, misses, swaps.load());
    if (swapping)
      std::printf("|   by queries since the swap: 0 / 1 / 2–9 / ≥ 10 | | CPU median %.0f / %.0f / %.0f / %.0f µs | | | "
                  "CPU p99 %.0f / %.0f / %.0f / %.0f µs | | |\n",
                  percentile(by_since[0], 0.5) * 1e6, percentile(by_since[1], 0.5) * 1e6, percentile(by_since[2], 0.5) * 1e6,
                  percentile(by_since[3], 0.5) * 1e6, percentile(by_since[0], 0.99) * 1e6, percentile(by_since[1], 0.99) * 1e6,
                  percentile(by_since[2], 0.99) * 1e6, percentile(by_since[3], 0.99) * 1e6);
    std::fflush(stdout);
  }
  std::printf("\nQuery times by the wall clock (p50, p99, max) and by the loop thread's CPU clock (p99: what the\n"
              "query costs, without the time the thread was preempted). A deadline miss: the query finished more\n"
              "than one period after its release.\n");
  return 0;
}
