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
#include <palpate/cloud_files.hpp>
#include <palpate/depth_camera.hpp>
#include <palpate/geometry/scene_io.hpp>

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
  bool center_set = false;
  auto need = [&](int i, int n) {
    if (i + n >= argc) {
      std::fprintf(stderr, "palpate_record_clouds: %s needs %d value(s)\n", argv[i], n);
      std::exit(2);
    }
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out") need(i, 1), out = argv[++i];
    else if (a == "--scene") need(i, 1), scene = argv[++i];
    else if (a == "--frames") need(i, 1), frames = std::atoi(argv[++i]);
    else if (a == "--format") need(i, 1), format = argv[++i];
    else if (a == "--width") need(i, 1), m.width = std::atoi(argv[++i]);
    else if (a == "--height") need(i, 1), m.height = std::atoi(argv[++i]);
    else if (a == "--fx") need(i, 1), m.fx = std::atof(argv[++i]);
    else if (a == "--fy") need(i, 1), m.fy = std::atof(argv[++i]);
    else if (a == "--cx") need(i, 1), m.cx = std::atof(argv[++i]), center_set = true;
    else if (a == "--cy") need(i, 1), m.cy = std::atof(argv[++i]), center_set = true;
    else if (a == "--xyz") need(i, 3), xyz = {std::atof(argv[i + 1]), std::atof(argv[i + 2]), std::atof(argv[i + 3])}, i += 3;
    else if (a == "--rpy") need(i, 3), rpy = {std::atof(argv[i + 1]), std::atof(argv[i + 2]), std::atof(argv[i + 3])}, i += 3;
    else if (a == "--noise") need(i, 1), m.noise = std::atoi(argv[++i]) != 0;
    else if (a == "--dropout") need(i, 1), m.dropout = std::atof(argv[++i]);
    else if (a == "--rate_hz") need(i, 1), rate_hz = std::atof(argv[++i]);
    else if (a == "--breathe_m") need(i, 1), breathe_m = std::atof(argv[++i]);
    else if (a == "--period_s") need(i, 1), period_s = std::atof(argv[++i]);
    else if (a == "--seed") need(i, 1), seed = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "palpate_record_clouds: unknown option '%s' (see the header of record_clouds.cpp)\n", a.c_str());
      return 2;
    }
  }
  if (out.empty() || frames < 1 || m.width < 2 || m.height < 2 || rate_hz <= 0 || period_s <= 0 ||
      (format != "pcd" && format != "ply")) {
    std::fprintf(stderr, "palpate_record_clouds: need --out DIR, --frames ≥ 1, a size ≥ 2 x 2, --format pcd|ply\n");
    return 2;
  }
  if (!center_set) m.cx = (m.width - 1) / 2.0, m.cy = (m.height - 1) / 2.0;
  try {
    const auto parts = collision::load_scene_file(palpate::resolve_data_path(scene), palpate::data_dir());
    sensors::DepthCamera camera(collision::merge(parts), m, static_cast<uint32_t>(seed));
    std::filesystem::create_directories(out);
    const Eigen::Isometry3d X_SC0 = collision::pose_from_xyz_rpy(xyz, rpy);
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
