// palpate_record_clouds: renders the simulated depth camera's frames of a scene into PCD or
// PLY files, for palpate::CloudPlayer (a recording without hardware). With --breathe the
// camera moves along its optical axis by ±breathe_m over period_s: played back against a
// fixed registered pose, the surface rises and falls like a breathing organ, with the
// same mesh topology from frame to frame.
//
// usage: palpate_record_clouds --out DIR [--scene FILE] [--frames N] [--format pcd|ply]
//          [--width W --height H --fx F --fy F] [--xyz X Y Z] [--rpy R P Y] [--noise 0|1]
//          [--dropout P] [--rate_hz R] [--breathe_m A --period_s T] [--seed S]
#include <palpate/base/data_path.hpp>
#include <palpate/sensors/cloud_files.hpp>
#include <palpate/sensors/depth_camera.hpp>
#include <palpate/geometry/scene_io.hpp>

#include <palpate/base/command_line.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

using namespace palpate;

int main(int argc, char** argv) {
  std::string out, scene = "config/scenes/default.yaml", format = "pcd";
  int frames = 10, seed = 1;
  double rate_hz = 10, breathe_m = 0, period_s = 4;
  sensors::CameraModel m;
  m.width = 160;
  m.height = 120;
  m.fx = m.fy = 131.25;
  Eigen::Vector3d xyz(0, 0, -0.02), rpy(M_PI, 0, 0);
  std::vector<double> xyz_v{xyz.x(), xyz.y(), xyz.z()}, rpy_v{rpy.x(), rpy.y(), rpy.z()};
  int noise = m.noise ? 1 : 0;
  CLI::App app{"palpate_record_clouds: the simulated depth camera to PCD/PLY files (for palpate::CloudPlayer)"};
  app.option_defaults()->always_capture_default();
  app.add_option("--out", out, "output directory (relative: the working directory)")->required();
  app.add_option("--scene", scene, "scene file the camera sees");
  app.add_option("--frames", frames, "clouds to write");
  app.add_option("--format", format, "pcd | ply")->check(CLI::IsMember({"pcd", "ply"}));
  app.add_option("--width", m.width, "image width, px");
  app.add_option("--height", m.height, "image height, px");
  app.add_option("--fx", m.fx, "focal length x, px");
  app.add_option("--fy", m.fy, "focal length y, px");
  app.add_option("--cx", m.cx, "principal point x, px (default: the image centre)");
  app.add_option("--cy", m.cy, "principal point y, px (default: the image centre)");
  app.add_option("--xyz", xyz_v, "camera position X_SC in the scene frame, m")->expected(3);
  app.add_option("--rpy", rpy_v, "camera orientation, rad (roll pitch yaw)")->expected(3);
  app.add_option("--noise", noise, "depth noise and dropouts: 1 on, 0 off");
  app.add_option("--dropout", m.dropout, "random dropout fraction");
  app.add_option("--rate_hz", rate_hz, "frames per second (the time stamps and the breathing)");
  app.add_option("--breathe_m", breathe_m, "breathing motion amplitude of the scene along z, m");
  app.add_option("--period_s", period_s, "breathing period, s");
  app.add_option("--seed", seed, "noise seed");
  if (const auto status = palpate::parse_command_line(app, argc, argv)) return *status;
  const bool center_set = app.count("--cx") > 0 || app.count("--cy") > 0;
  m.noise = noise != 0;
  xyz = Eigen::Vector3d(xyz_v[0], xyz_v[1], xyz_v[2]);
  rpy = Eigen::Vector3d(rpy_v[0], rpy_v[1], rpy_v[2]);
  if (out.empty() || frames < 1 || m.width < 2 || m.height < 2 || rate_hz <= 0 || period_s <= 0 ||
      (format != "pcd" && format != "ply")) {
    std::fprintf(stderr, "palpate_record_clouds: need --out DIR, --frames ≥ 1, a size ≥ 2 x 2, --format pcd|ply\n");
    return 2;
  }
  if (!center_set) m.cx = (m.width - 1) / 2.0, m.cy = (m.height - 1) / 2.0;
  try {
    const auto parts = geometry::load_scene_file(palpate::resolve_data_path(scene), palpate::data_dir());
    sensors::DepthCamera camera(geometry::merge(parts), m, static_cast<uint32_t>(seed));
    std::filesystem::create_directories(out);
    const Eigen::Isometry3d X_SC0 = geometry::pose_from_xyz_rpy(xyz, rpy);
    std::vector<float> points;
    for (int k = 0; k < frames; ++k) {
      // Moving the camera by +d along its z moves the surface by −d in the camera frame.
      const double d = breathe_m * std::sin(2 * M_PI * k / (rate_hz * period_s));
      Eigen::Isometry3d X_SC = X_SC0;
      X_SC.translation() += X_SC0.linear().col(2) * d;
      const size_t valid = camera.render(X_SC, points);
      char name[64];
      std::snprintf(name, sizeof name, "/cloud_%04d.%s", k, format.c_str());
      sensors::save_cloud_file(out + name, points, m.width, m.height);
      std::printf("%s%s: %zu points\n", out.c_str(), name, valid);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "palpate_record_clouds: %s\n", e.what());
    return 1;
  }
  return 0;
}
