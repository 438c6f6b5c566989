// A simulated depth camera: ray casts a scene mesh (Embree) from a pose with pinhole
// intrinsics into an organized cloud, with a depth-camera noise model. No DDS.
//
// Frames: camera C with x right, y down, z forward (the ROS optical convention); X_SC is the
// camera's pose in the scene frame S. Points are returned in C (m); a pixel without a return
// (no hit, out of range, dropout) is NaN in x, y and z.
//
// Noise (structured-light / stereo cameras, e.g. Khoshelham & Elberink 2012): depth noise
// σ(z) = sigma0 + sigma2·z² along the ray, and dropouts where the surface is seen at a grazing
// angle (cos θ < cos_grazing, θ between the ray and the surface normal) plus a random dropout
// fraction. Deterministic for a given seed.
#pragma once

#include <palpate/geometry/triangle_mesh.hpp>

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

namespace palpate::sensors {

struct CameraModel {
  int width = 640, height = 480;
  double fx = 525, fy = 525, cx = 319.5, cy = 239.5;  ///< pixels
  double min_range_m = 0.05, max_range_m = 2.0;
  double sigma0_m = 0.0005, sigma2_per_m = 0.0015;    ///< σ(z) = sigma0 + sigma2·z²
  double cos_grazing = 0.17;                          ///< dropout below this cos θ (≈ 80°)
  double dropout = 0.002;                             ///< random dropout fraction
  bool noise = true;
};

struct DepthCameraImpl;

class DepthCamera {
 public:
  /// Builds the Embree scene once (throws std::runtime_error on an empty mesh or Embree error).
  DepthCamera(const geometry::TriangleMesh& scene_S, const CameraModel& model, uint32_t seed = 1);
  ~DepthCamera();
  /// Renders from X_SC into xyz (3 floats per pixel, row-major, width × height), reusing it.
  /// Returns the number of valid points.
  size_t render(const Eigen::Isometry3d& X_SC, std::vector<float>& xyz);
  const CameraModel& model() const { return model_; }

 private:
  CameraModel model_;
  std::unique_ptr<DepthCameraImpl> impl_;
};

}  // namespace palpate::sensors
