#include <palpate/sensors/depth_camera.hpp>

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace palpate::sensors {

struct DepthCameraImpl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Eigen::Vector3f> normals;  // per triangle, unit
  std::mt19937 rng;
  ~DepthCameraImpl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

DepthCamera::DepthCamera(const geometry::TriangleMesh& m, const CameraModel& model, uint32_t seed)
    : model_(model), impl_(std::make_unique<DepthCameraImpl>()) {
  if (m.vertices.empty() || m.triangles.empty()) throw std::runtime_error("depth camera: empty scene mesh");
  if (model.width < 1 || model.height < 1 || !(model.fx > 0) || !(model.fy > 0))
    throw std::runtime_error("depth camera: bad intrinsics");
  DepthCameraImpl& d = *impl_;
  d.rng.seed(seed);
  d.device = rtcNewDevice("threads=1");
  if (!d.device) throw std::runtime_error("depth camera: Embree device error " + std::to_string(rtcGetDeviceError(nullptr)));
  d.scene = rtcNewScene(d.device);
  RTCGeometry g = rtcNewGeometry(d.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        m.vertices.size()));
  for (size_t i = 0; i < m.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(m.vertices[i](k));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), m.triangles.size()));
  d.normals.resize(m.triangles.size());
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const Eigen::Vector3i& f = m.triangles[t];
    for (int k = 0; k < 3; ++k) {
      if (f(k) < 0 || static_cast<size_t>(f(k)) >= m.vertices.size())
        throw std::runtime_error("depth camera: triangle " + std::to_string(t) + " has a bad index");
      idx[3 * t + k] = static_cast<unsigned>(f(k));
    }
    const Eigen::Vector3d n = (m.vertices[f(1)] - m.vertices[f(0)]).cross(m.vertices[f(2)] - m.vertices[f(0)]);
    d.normals[t] = n.norm() > 0 ? Eigen::Vector3f(n.normalized().cast<float>()) : Eigen::Vector3f::UnitZ();
  }
  rtcCommitGeometry(g);
  rtcAttachGeometry(d.scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(d.scene);
  if (rtcGetDeviceError(d.device) != RTC_ERROR_NONE) throw std::runtime_error("depth camera: Embree could not build the scene");
}

DepthCamera::~DepthCamera() = default;

size_t DepthCamera::render(const Eigen::Isometry3d& X_SC, std::vector<float>& xyz) {
  DepthCameraImpl& d = *impl_;
  const CameraModel& c = model_;
  xyz.resize(static_cast<size_t>(c.width) * c.height * 3);
  const Eigen::Matrix3f R = X_SC.linear().cast<float>();
  const Eigen::Vector3f o = X_SC.translation().cast<float>();
  std::normal_distribution<float> gauss(0.f, 1.f);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  size_t valid = 0;
  for (int r = 0; r < c.height; ++r)
    for (int i = 0; i < c.width; ++i) {
      float* out = &xyz[3 * (static_cast<size_t>(r) * c.width + i)];
      // Ray through the pixel centre in C (z = 1), then into S.
      const Eigen::Vector3f dir_C((i - c.cx) / c.fx, (r - c.cy) / c.fy, 1.f);
      const Eigen::Vector3f dir_S = R * dir_C;
      RTCRayHit rh;
      rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
      rh.ray.dir_x = dir_S.x(), rh.ray.dir_y = dir_S.y(), rh.ray.dir_z = dir_S.z();
      rh.ray.tnear = 0.f;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = 0xFFFFFFFF;
      rh.ray.flags = 0;
      rh.ray.time = 0.f;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(d.scene, &ctx, &rh);
      out[0] = out[1] = out[2] = nan;
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      float z = rh.ray.tfar;  // along dir_C, whose z is 1: tfar is the depth
      if (z < c.min_range_m || z > c.max_range_m) continue;
      if (c.noise) {
        const Eigen::Vector3f& n = d.normals[rh.hit.primID];
        const float cos_theta = std::abs(n.dot(dir_S.normalized()));
        if (cos_theta < c.cos_grazing || uni(d.rng) < c.dropout) continue;
        z += static_cast<float>(c.sigma0_m + c.sigma2_per_m * z * z) * gauss(d.rng);
      }
      out[0] = dir_C.x() * z;
      out[1] = dir_C.y() * z;
      out[2] = z;
      ++valid;
    }
  return valid;
}

}  // namespace palpate::sensors
