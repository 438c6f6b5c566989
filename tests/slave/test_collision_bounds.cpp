// palpate::Collision against hostile input over loopback DDS (issue 11, items 4, 6, 8): a
// pose outside the workspace or a velocity beyond the bound is refused — no contact from it,
// counted and named in the status until good input comes back; a mesh beyond the topic
// limits (size, coordinates) is refused the same way and the scene kept; and a large mesh
// that is allowed builds without stalling the contacts.
#include <palpate/framework/component.hpp>
#include <palpate/framework/pose_msgs.hpp>
#include <palpate/framework/stamp.hpp>
#include <palpate/geometry/test_surfaces.hpp>
#include <palpate/msgs.hpp>

#include "component_test.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

using namespace palpate;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
using TwistStamped = geometry_msgs::msg::dds_::TwistStamped_;
using ContactState = palpate_msgs::msg::dds_::ContactState_;
using SceneMesh = palpate_msgs::msg::dds_::SceneMesh_;

namespace {
std::shared_ptr<dds::Participant> participant() { return test::participant(172); }  // this test's own domain
std::shared_ptr<dds::QosConfig> qos() { return test::repo_qos(); }

ComponentContext context(const std::string& ns, const std::string& params) {
  std::map<std::string, std::string> remap;
  for (const char* port : {"psm_cp", "psm_cv", "scene_mesh", "contact", "scene"}) remap[port] = "/" + ns + "/" + port;
  return test::context(participant(), "palpate::Collision", params, remap);
}

/// A square plate of half-width `half` (m) and cell `step` (m) in z = 0 of K, K at height z in S.
SceneMesh plate(const std::string& id, uint32_t revision, double z, double half = 0.05, double step = 0.005) {
  SceneMesh m;
  m.id(id);
  m.revision(revision);
  m.header().frame_id("PSM1_base");
  m.pose().orientation().w(1);
  m.pose().position().z(z);
  const geometry::TriangleMesh mesh = geometry::fixtures::plane(half, step);
  to_msg(mesh.vertices, mesh.triangles, m.mesh());
  return m;
}

using test::value;

/// Publishes PSM poses on /NS/psm_cp, one per call, each with a new stamp (1 ms apart).
struct PoseSource {
  dds::Publisher<PoseStamped> pub;
  PoseStamped p;
  int64_t stamp_ns = dds::now_ns();  // collision refuses stamps more than 10 s from now
  explicit PoseSource(const std::string& ns) : pub(*participant(), "/" + ns + "/psm_cp", qos()->profile("loop")) {
    p.pose().orientation().w(1);
    at(Eigen::Vector3d(0.0012, -0.0031, 0.010));  // the SPR centre 10 mm above z = 0: 5 mm into a plate there
  }
  void at(const Eigen::Vector3d& p_SoT_S) { set_xyz(p.pose().position(), p_SoT_S); }
  int64_t send() {
    set_time(p.header().stamp(), stamp_ns += 1'000'000);
    pub.publish(p);
    return stamp_ns;
  }
};

/// Sends poses every 2 ms until pred(newest contact) holds (or 5 s pass).
template <class Pred>
bool until(PoseSource& poses, dds::Subscription<ContactState>& contact, Pred pred) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < end) {
    poses.send();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const auto c = contact.latest();
    if (c.sample && pred(*c.sample)) return true;
  }
  return false;
}
}  // namespace

TEST(CollisionBounds, APoseOutsideTheWorkspaceIsRefusedAndTheLastGoodContactAges) {
  auto comp = test::start(context("CB1", "{scene: '', strategy: nearest, max_tip_distance_m: 0.5}"));
  PoseSource poses("CB1");
  dds::Publisher<SceneMesh> meshes(*participant(), "/CB1/scene_mesh", qos()->profile("scene"));
  dds::Subscription<ContactState> contact(*participant(), "/CB1/contact", qos()->profile("loop"));
  ASSERT_TRUE(test::wait_until([&] { return meshes.matched() > 0; }));
  meshes.publish(plate("plate", 1, 0.0));
  ASSERT_TRUE(until(poses, contact, [](const ContactState& c) { return c.in_contact(); }));
  const int64_t good_stamp = to_ns(contact.latest().sample->header().stamp());

  // Finite and absurd: before the bound, a 1e30 m penetration went out.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, -1e30), Eigen::Vector3d(0, 0, 0.6), Eigen::Vector3d(0.4, 0.4, 0.0)}) {
    SCOPED_TRACE(p.transpose());
    poses.at(p);
    ASSERT_TRUE(test::wait_until([&] {
      poses.send();
      return comp->figures().last_error.find("psm_cp refused") != std::string::npos;
    }));
    for (int i = 0; i < 20; ++i) poses.send();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const auto c = contact.latest();
    EXPECT_LE(to_ns(c.sample->header().stamp()), good_stamp + 5'000'000) << "a contact was published for a refused pose";
    EXPECT_LT(std::abs(c.sample->penetration_depth()), 0.02);
  }
  const ComponentFigures f = comp->figures();
  EXPECT_NE(f.last_error.find("the tip is 0.566 m from the base origin, beyond max_tip_distance_m 0.5"), std::string::npos)
      << f.last_error;
  EXPECT_GE(std::stoull(value(f, "poses_rejected_outside_workspace")), 3u);

  // Good again: contacts resume and the error clears (the counter stays).
  poses.at(Eigen::Vector3d(0.0012, -0.0031, 0.010));
  ASSERT_TRUE(until(poses, contact, [&](const ContactState& c) { return to_ns(c.header().stamp()) > good_stamp + 100'000'000; }));
  EXPECT_NEAR(contact.latest().sample->penetration_depth(), 0.005, 1e-9);
  EXPECT_TRUE(comp->figures().last_error.empty()) << comp->figures().last_error;
  EXPECT_GE(std::stoull(value(comp->figures(), "poses_rejected_outside_workspace")), 3u);
  comp->deactivate();
}

TEST(CollisionBounds, AnImplausibleVelocityIsDroppedAndNamedUntilAPlausibleOneComes) {
  auto comp = test::start(context("CB2", "{scene: '', strategy: nearest, max_tip_speed: 2.0}"));
  PoseSource poses("CB2");
  dds::Publisher<SceneMesh> meshes(*participant(), "/CB2/scene_mesh", qos()->profile("scene"));
  dds::Publisher<TwistStamped> cv(*participant(), "/CB2/psm_cv", qos()->profile("loop"));
  dds::Subscription<ContactState> contact(*participant(), "/CB2/contact", qos()->profile("loop"));
  ASSERT_TRUE(test::wait_until([&] { return meshes.matched() > 0 && cv.matched() > 0; }));
  meshes.publish(plate("plate", 1, 0.0));
  ASSERT_TRUE(until(poses, contact, [](const ContactState& c) { return c.in_contact(); }));
  TwistStamped v;
  const auto moving = [&](double vz) {  // a fresh velocity before each pose (the component takes ≤ 20 ms old)
    v.twist().linear().z(vz);
    return [&, vz](const ContactState& c) {
      cv.publish(v);
      return c.in_contact() && std::abs(c.velocity().z() - (std::abs(vz) <= 2.0 ? vz : 0.0)) < 1e-9;
    };
  };
  ASSERT_TRUE(until(poses, contact, moving(-0.1))) << "a plausible velocity goes into the contact";
  ASSERT_TRUE(until(poses, contact, moving(-1e12))) << "1e12 m/s must not reach the damping term";
  ComponentFigures f = comp->figures();
  EXPECT_NE(f.last_error.find("psm_cv refused: 1e+12 m/s, beyond max_tip_speed 2"), std::string::npos) << f.last_error;
  EXPECT_GE(std::stoull(value(f, "velocities_rejected")), 1u);
  ASSERT_TRUE(until(poses, contact, moving(-0.1)));
  EXPECT_TRUE(comp->figures().last_error.empty()) << comp->figures().last_error;
  comp->deactivate();
}

TEST(CollisionBounds, MeshesBeyondTheTopicLimitsAreRefusedNamedAndCleared) {
  auto comp = test::start(context("CB3", "{scene: '', strategy: nearest, max_mesh_triangles: 1000, max_coordinate_m: 2.0}"));
  PoseSource poses("CB3");
  dds::Publisher<SceneMesh> meshes(*participant(), "/CB3/scene_mesh", qos()->profile("scene"));
  dds::Subscription<ContactState> contact(*participant(), "/CB3/contact", qos()->profile("loop"));
  ASSERT_TRUE(test::wait_until([&] { return meshes.matched() > 0; }));
  meshes.publish(plate("plate", 1, 0.0));
  ASSERT_TRUE(until(poses, contact, [](const ContactState& c) { return c.in_contact(); }));
  const auto error_has = [&](const std::string& s) {
    return test::wait_until([&] { return comp->figures().last_error.find(s) != std::string::npos; });
  };
  meshes.publish(plate("plate", 2, -0.002, 0.05, 0.0025));  // 40 × 40 cells: 3200 triangles
  EXPECT_TRUE(error_has("scene_mesh 'plate' rejected: 3200 triangles, more than max_mesh_triangles 1000"))
      << comp->figures().last_error;
  EXPECT_EQ(value(comp->figures(), "scene_mesh_rejected_too_large"), "1");

  SceneMesh far = plate("plate", 3, 0.0);
  far.pose().position().x(5e10);
  meshes.publish(far);
  EXPECT_TRUE(error_has("scene_mesh 'plate' rejected: a vertex 5e+10 m from the scene origin, beyond max_coordinate_m 2 m"))
      << comp->figures().last_error;
  EXPECT_EQ(value(comp->figures(), "scene_mesh_rejected_out_of_bounds"), "1");
  EXPECT_NEAR(contact.latest().sample->penetration_depth(), 0.005, 1e-9) << "a refused mesh must not replace the good one";

  SceneMesh flat = plate("plate", 4, 0.0);
  for (auto& p : flat.mesh().vertices()) p.y(0);  // every triangle collapses to a line
  meshes.publish(flat);
  EXPECT_TRUE(error_has("scene_mesh 'plate' rejected: mesh: every triangle is degenerate")) << comp->figures().last_error;
  EXPECT_EQ(value(comp->figures(), "scene_mesh_rejected_malformed"), "1");

  meshes.publish(plate("plate", 5, -0.002));  // good again
  ASSERT_TRUE(until(poses, contact, [](const ContactState& c) { return std::abs(c.penetration_depth() - 0.003) < 1e-9; }));
  EXPECT_TRUE(test::wait_until([&] { return comp->figures().last_error.empty(); })) << comp->figures().last_error;
  comp->deactivate();
}

// ---- a large mesh that is allowed, built while poses arrive at 1 kHz from another process ----
namespace {
// 700 × 700 cells of 1 mm: 980 000 triangles, 491 401 vertices (the default limit is 1 M).
// PALPATE_TEST_LARGE_CELLS=N measures another size; PALPATE_TEST_LARGE_MESH_REMOTE=1 sends
// the mesh from the pose process instead (docs/slave_side.md, "Input bounds": that stall is
// the DDS receive path's, not the builder's, and is not fixed).
int large_cells() {
  const char* n = std::getenv("PALPATE_TEST_LARGE_CELLS");
  return n ? std::atoi(n) : 700;
}
bool remote_mesh() { return std::getenv("PALPATE_TEST_LARGE_MESH_REMOTE") != nullptr; }
SceneMesh large_plate() { return plate("large", 1, 0.0, large_cells() * 0.0005, 0.001); }
const char* kSenderEnv = "PALPATE_TEST_LARGE_MESH_NS";
}  // namespace

// Run by LargeMeshBuildsWithoutStallingContacts in a child process, as psm_sim would be:
// PSM poses at 1 kHz until killed (and the large mesh after 1.5 s if remote_mesh()).
TEST(CollisionBounds, DISABLED_PoseSender) {
  const char* ns = std::getenv(kSenderEnv);
  ASSERT_NE(ns, nullptr);
  dds::Publisher<PoseStamped> pose_pub(*participant(), std::string("/") + ns + "/psm_cp", qos()->profile("loop"));
  dds::Publisher<SceneMesh> meshes(*participant(), std::string("/") + ns + "/scene_mesh", qos()->profile("scene"));
  ASSERT_TRUE(test::wait_until([&] { return meshes.matched() > 0 && pose_pub.matched() > 0; }, 10.0));
  std::thread mesh_thread([&] {
    if (!remote_mesh()) return;
    const SceneMesh big = large_plate();
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    meshes.publish(big);
  });
  PoseStamped p;
  p.pose().orientation().w(1);
  p.pose().position().z(0.010);
  auto next = std::chrono::steady_clock::now();
  for (;;) {  // until the test kills this process
    set_time(p.header().stamp(), dds::now_ns());
    pose_pub.publish(p);
    next += std::chrono::milliseconds(1);
    std::this_thread::sleep_until(next);
  }
}

TEST(CollisionBounds, LargeMeshBuildsWithoutStallingContacts) {
  const size_t triangles = 2 * size_t(large_cells()) * large_cells();
  const std::string limit = std::to_string(std::max<size_t>(triangles, 1'000'000));
  auto comp = test::start(context("CB4", "{scene: '', strategy: proxy, max_mesh_triangles: " + limit +
                                             ", max_mesh_vertices: " + limit + ", max_scene_triangles: " + limit + "}"));
  // Receive times of every contact, preallocated (the callback runs on the vendor thread).
  std::vector<int64_t> received_ns(200'000);
  std::atomic<size_t> n_received{0};
  dds::Subscription<ContactState> contact(*participant(), "/CB4/contact", qos()->profile("loop"),
                                          [&](const ContactState&, const dds::SampleInfo& info) {
                                            const size_t i = n_received.load(std::memory_order_relaxed);
                                            if (i < received_ns.size()) received_ns[i] = info.reception_steady_ns;
                                            n_received.store(i + 1, std::memory_order_release);
                                          });
  dds::Publisher<SceneMesh> meshes(*participant(), "/CB4/scene_mesh", qos()->profile("scene"));
  const SceneMesh big = remote_mesh() ? SceneMesh() : large_plate();
  const auto max_gap_ms = [&](size_t from, size_t to) {
    int64_t gap = 0;
    for (size_t i = from + 1; i < to && i < received_ns.size(); ++i) gap = std::max(gap, received_ns[i] - received_ns[i - 1]);
    return gap * 1e-6;
  };
  setenv(kSenderEnv, "CB4", 1);
  const std::string filter = "--gtest_filter=CollisionBounds.DISABLED_PoseSender";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/proc/self/exe", "test_collision_bounds", filter.c_str(), "--gtest_also_run_disabled_tests", nullptr);
    _exit(127);
  }
  ASSERT_GT(pid, 0);
  const bool started = test::wait_until([&] { return n_received.load() > 0; }, 10.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // idle: before the mesh
  const size_t idle_end = n_received.load();
  const auto t0 = std::chrono::steady_clock::now();
  if (!remote_mesh()) meshes.publish(big);  // delivered in this process: only the builder's work is measured
  // The empty scene was not built: the large mesh is build 1.
  const bool built = started && test::wait_until([&] { return value(comp->figures(), "scene_builds") == "1"; }, 50.0);
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // the swap, the announcement
  const size_t end = n_received.load();
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ASSERT_TRUE(built) << comp->figures().last_error;
  const double idle_gap_ms = max_gap_ms(0, idle_end), busy_gap_ms = max_gap_ms(idle_end, end);
  std::printf("contacts: idle max gap %.1f ms; a %zu-triangle mesh (%s) built within %.1f s: max gap %.1f ms, %.0f /s\n",
              idle_gap_ms, triangles, remote_mesh() ? "from the pose process" : "delivered in process", build_s, busy_gap_ms,
              (end - idle_end) / (build_s + 1.0));
  // Measured here under other engineers' load: 11-117 ms (idle 5-10 ms), the build 4.6-10 s;
  // in a CI run with another test on the second core, 601 ms within a 6.4 s build. A build on
  // the loop, or a builder holding the query thread's lock, stalls the contacts for the whole
  // build: the bound is the build's own duration, measured in the same run (a quarter of it),
  // so that load that slows both does not decide the result. The gaps' size under a quiet
  // machine is a figure, printed above and in docs/hostile_input.md.
  EXPECT_LT(busy_gap_ms, 0.25 * build_s * 1e3) << "the large mesh stalled the contacts";
  comp->deactivate();
}
