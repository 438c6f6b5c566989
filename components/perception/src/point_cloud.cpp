#include <palpate/perception/point_cloud.hpp>

#include <pcl/common/io.h>
#include <pcl/features/normal_3d.h>
#include <pcl/filters/crop_box.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/search/kdtree.h>
#include <pcl/surface/gp3.h>
#include <pcl/surface/organized_fast_mesh.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

namespace palpate::perception {

namespace {
bool host_is_big_endian() {
  const uint16_t one = 1;
  uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 0;
}
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

XyzLayout check_layout(const CloudView& c) {
  const auto fail = [](const std::string& what) { throw CloudError("point cloud: " + what); };
  if (c.width == 0 || c.height == 0) fail("no points (width " + std::to_string(c.width) + ", height " + std::to_string(c.height) + ")");
  if (c.is_bigendian != host_is_big_endian()) fail(std::string(c.is_bigendian ? "big" : "little") + "-endian data on a " +
                                                   (host_is_big_endian() ? "big" : "little") + "-endian host");
  if (c.point_step == 0) fail("point_step is 0");
  if (static_cast<uint64_t>(c.row_step) < static_cast<uint64_t>(c.width) * c.point_step)
    fail("row_step " + std::to_string(c.row_step) + " < width × point_step = " +
         std::to_string(static_cast<uint64_t>(c.width) * c.point_step));
  const uint64_t expected = static_cast<uint64_t>(c.height) * c.row_step;
  if (c.size != expected)
    fail("data holds " + std::to_string(c.size) + " bytes, height × row_step = " + std::to_string(expected));
  XyzLayout l;
  int type[3] = {0, 0, 0};
  bool found[3] = {false, false, false};
  for (const CloudField& f : c.fields) {
    int size = 0;
    switch (f.datatype) {
      case INT8: case UINT8: size = 1; break;
      case INT16: case UINT16: size = 2; break;
      case INT32: case UINT32: case FLOAT32: size = 4; break;
      case FLOAT64: size = 8; break;
      default: fail("field '" + f.name + "' has unknown datatype " + std::to_string(f.datatype));
    }
    if (static_cast<uint64_t>(f.offset) + static_cast<uint64_t>(size) * std::max<uint32_t>(1, f.count) > c.point_step)
      fail("field '" + f.name + "' (offset " + std::to_string(f.offset) + ") runs past point_step " + std::to_string(c.point_step));
    const int axis = f.name == "x" ? 0 : f.name == "y" ? 1 : f.name == "z" ? 2 : -1;
    if (axis < 0) continue;
    if (found[axis]) fail("field '" + f.name + "' appears twice");
    if (f.datatype != FLOAT32 && f.datatype != FLOAT64) fail("field '" + f.name + "' is not FLOAT32 or FLOAT64");
    found[axis] = true;
    type[axis] = f.datatype;
    l.offset[axis] = f.offset;
  }
  for (int a = 0; a < 3; ++a)
    if (!found[a]) fail(std::string("no field '") + "xyz"[a] + "'");
  if (type[0] != type[1] || type[1] != type[2]) fail("x, y and z have different datatypes");
  l.f64 = type[0] == FLOAT64;
  return l;
}

void extract_xyz(const CloudView& c, const XyzLayout& l, pcl::PointCloud<pcl::PointXYZ>& out) {
  out.resize(static_cast<size_t>(c.width) * c.height);
  out.width = c.width;
  out.height = c.height;
  out.is_dense = true;
  for (uint32_t r = 0; r < c.height; ++r)
    for (uint32_t i = 0; i < c.width; ++i) {
      const uint8_t* p = c.data + static_cast<size_t>(r) * c.row_step + static_cast<size_t>(i) * c.point_step;
      float v[3];
      for (int a = 0; a < 3; ++a) {
        if (l.f64) {
          double d;
          std::memcpy(&d, p + l.offset[a], 8);
          v[a] = static_cast<float>(d);
        } else {
          std::memcpy(&v[a], p + l.offset[a], 4);
        }
      }
      pcl::PointXYZ& q = out.points[static_cast<size_t>(r) * c.width + i];
      if (std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2])) {
        q.x = v[0], q.y = v[1], q.z = v[2];
      } else {
        q.x = q.y = q.z = std::numeric_limits<float>::quiet_NaN();
        out.is_dense = false;
      }
    }
}

namespace {
/// Keeps the vertices the triangles use (finite ones only) and renumbers.
geometry::TriangleMesh compact(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std::vector<pcl::Vertices>& polys,
                                double max_edge_m) {
  geometry::TriangleMesh m;
  std::vector<int> index(cloud.size(), -1);
  const double max2 = max_edge_m > 0 ? max_edge_m * max_edge_m : INFINITY;
  for (const pcl::Vertices& p : polys) {
    if (p.vertices.size() != 3) continue;
    bool ok = true;
    Eigen::Vector3d v[3];
    for (int k = 0; k < 3 && ok; ++k) {
      const pcl::PointXYZ& q = cloud.points[p.vertices[k]];
      ok = std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
      v[k] = Eigen::Vector3d(q.x, q.y, q.z);
    }
    if (!ok) continue;
    if ((v[0] - v[1]).squaredNorm() > max2 || (v[1] - v[2]).squaredNorm() > max2 || (v[2] - v[0]).squaredNorm() > max2)
      continue;
    Eigen::Vector3i t;
    for (int k = 0; k < 3; ++k) {
      int& i = index[p.vertices[k]];
      if (i < 0) {
        i = static_cast<int>(m.vertices.size());
        m.vertices.push_back(v[k]);
      }
      t(k) = i;
    }
    m.triangles.push_back(t);
  }
  return m;
}
}  // namespace

geometry::TriangleMesh mesh_cloud(const pcl::PointCloud<pcl::PointXYZ>& in, const MeshingOptions& o, StageTimes* times) {
  StageTimes local;
  StageTimes& st = times ? *times : local;
  auto t0 = std::chrono::steady_clock::now();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>(in));
  const bool organized = in.height > 1;
  if (o.crop) {
    if (organized) {
      // Keep the organization: points outside the box become NaN.
      for (auto& p : cloud->points) {
        const Eigen::Vector3f v = p.getVector3fMap();
        if ((v.array() < o.crop_min.array()).any() || (v.array() > o.crop_max.array()).any())
          p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
      }
      cloud->is_dense = false;
    } else {
      pcl::CropBox<pcl::PointXYZ> box;
      box.setMin(Eigen::Vector4f(o.crop_min.x(), o.crop_min.y(), o.crop_min.z(), 1));
      box.setMax(Eigen::Vector4f(o.crop_max.x(), o.crop_max.y(), o.crop_max.z(), 1));
      box.setInputCloud(cloud);
      pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
      box.filter(*out);
      cloud = out;
    }
  }
  if (organized && o.bin_px > 1) {
    // n × n blocks → one point: the mean of the block's points on the surface of the valid
    // pixel nearest its centre (within smooth_max_jump_m, so a block across a depth edge
    // does not average two surfaces). Uses every pixel (noise falls as 1/n) and cuts the
    // mesh n² times: a 640 × 480 frame becomes geometry fast enough for the loop.
    const int n = o.bin_px, w = static_cast<int>(cloud->width), h = static_cast<int>(cloud->height);
    const int bw = w / n, bh = h / n;
    if (bw < 2 || bh < 2) throw CloudError("point cloud: bin_px " + std::to_string(n) + " leaves fewer than 2 x 2 points");
    pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>(bw, bh));
    out->is_dense = false;
    for (int br = 0; br < bh; ++br)
      for (int bc = 0; bc < bw; ++bc) {
        float ref = NAN, best = INFINITY;
        for (int r = br * n; r < br * n + n; ++r)
          for (int c = bc * n; c < bc * n + n; ++c) {
            const float z = cloud->points[r * w + c].z;
            const float d = std::abs(r - br * n - (n - 1) / 2.0f) + std::abs(c - bc * n - (n - 1) / 2.0f);
            if (std::isfinite(z) && d < best) best = d, ref = z;
          }
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        int count = 0;
        if (std::isfinite(ref))
          for (int r = br * n; r < br * n + n; ++r)
            for (int c = bc * n; c < bc * n + n; ++c) {
              const pcl::PointXYZ& p = cloud->points[r * w + c];
              if (std::isfinite(p.z) && std::abs(p.z - ref) < o.smooth_max_jump_m) sum += p.getVector3fMap().cast<double>(), ++count;
            }
        pcl::PointXYZ& q = out->points[br * bw + bc];
        if (count == 0) q.x = q.y = q.z = std::numeric_limits<float>::quiet_NaN();
        else q.getVector3fMap() = (sum / count).cast<float>();
      }
    cloud = out;
  }
  if (organized && o.smooth_px > 0) {
    // Depth noise would tilt every small triangle (σ 0.5 mm over 1–2 mm pixels is ±15°),
    // which the hand feels as a rough surface. Each point moves along its ray to a local
    // fit over the valid neighbours on the same surface (within smooth_max_jump_m): a plane
    // in inverse depth over the pixel offsets, which is exact for any plane seen by a
    // pinhole camera — a plain mean is biased by the slope wherever the neighbourhood is
    // one-sided (image borders, holes): 0.2 mm on a plane tilted 6° (test_third_party).
    const int w = static_cast<int>(cloud->width), h = static_cast<int>(cloud->height), k = o.smooth_px;
    pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>(*cloud));
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        const pcl::PointXYZ& p = cloud->points[r * w + c];
        if (!std::isfinite(p.z) || p.z <= 0) continue;
        Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
        Eigen::Vector3d b = Eigen::Vector3d::Zero();
        double sum_w = 0;
        int n = 0;
        for (int dr = -k; dr <= k; ++dr)
          for (int dc = -k; dc <= k; ++dc) {
            const int rr = r + dr, cc = c + dc;
            if (rr < 0 || rr >= h || cc < 0 || cc >= w) continue;
            const float z = cloud->points[rr * w + cc].z;
            if (!(std::isfinite(z) && z > 0 && std::abs(z - p.z) < o.smooth_max_jump_m)) continue;
            const Eigen::Vector3d g(1, dr, dc);
            A += g * g.transpose();
            b += g / z;
            sum_w += 1 / z;
            ++n;
          }
        // The fit needs the neighbours to span two directions; else their mean.
        double inv_z = sum_w / n;
        if (n >= 4 && std::abs(A.determinant()) > 1e-6) inv_z = A.ldlt().solve(b)(0);
        if (!(inv_z > 0)) continue;
        const float scale = static_cast<float>(1 / inv_z / p.z);
        pcl::PointXYZ& q = out->points[r * w + c];
        q.x = p.x * scale, q.y = p.y * scale, q.z = p.z * scale;
      }
    cloud = out;
  }
  if (!organized) {
    std::vector<int> keep;
    pcl::PointCloud<pcl::PointXYZ>::Ptr finite(new pcl::PointCloud<pcl::PointXYZ>);
    cloud->is_dense = false;
    pcl::removeNaNFromPointCloud(*cloud, *finite, keep);
    cloud = finite;
    if (o.voxel_m > 0 && !cloud->empty()) {
      pcl::VoxelGrid<pcl::PointXYZ> grid;
      grid.setLeafSize(o.voxel_m, o.voxel_m, o.voxel_m);
      grid.setInputCloud(cloud);
      pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
      grid.filter(*out);
      cloud = out;
    }
    if (o.outlier_k > 0 && cloud->size() > static_cast<size_t>(o.outlier_k)) {
      pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
      sor.setMeanK(o.outlier_k);
      sor.setStddevMulThresh(o.outlier_std);
      sor.setInputCloud(cloud);
      pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
      sor.filter(*out);
      cloud = out;
    }
  }
  st.filter_s = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  std::vector<pcl::Vertices> polys;
  if (organized) {
    pcl::OrganizedFastMesh<pcl::PointXYZ> ofm;
    // Adaptive cut picks each quad's diagonal by its depths, so noise changes the topology
    // from frame to frame; a fixed diagonal keeps it while the valid pixels stay the same,
    // and the collision component refits its BVH instead of building a new one.
    ofm.setTriangulationType(o.stable_topology ? pcl::OrganizedFastMesh<pcl::PointXYZ>::TRIANGLE_RIGHT_CUT
                                               : pcl::OrganizedFastMesh<pcl::PointXYZ>::TRIANGLE_ADAPTIVE_CUT);
    ofm.setTrianglePixelSize(std::max(1, o.organized_step));
    ofm.setInputCloud(cloud);
    ofm.reconstruct(polys);
  } else {
    if (cloud->size() < 3) throw CloudError("point cloud: fewer than 3 finite points after filtering");
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    ne.setInputCloud(cloud);
    ne.setSearchMethod(tree);
    ne.setKSearch(12);
    pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
    ne.compute(*normals);
    pcl::PointCloud<pcl::PointNormal>::Ptr with_normals(new pcl::PointCloud<pcl::PointNormal>);
    pcl::concatenateFields(*cloud, *normals, *with_normals);
    pcl::search::KdTree<pcl::PointNormal>::Ptr tree2(new pcl::search::KdTree<pcl::PointNormal>);
    tree2->setInputCloud(with_normals);
    pcl::GreedyProjectionTriangulation<pcl::PointNormal> gp3;
    gp3.setSearchRadius(o.greedy_radius_m);
    gp3.setMu(2.5);
    gp3.setMaximumNearestNeighbors(100);
    gp3.setMaximumSurfaceAngle(M_PI / 4);
    gp3.setMinimumAngle(M_PI / 18);
    gp3.setMaximumAngle(2 * M_PI / 3);
    gp3.setNormalConsistency(false);
    gp3.setInputCloud(with_normals);
    gp3.setSearchMethod(tree2);
    gp3.reconstruct(polys);
  }
  st.mesh_s = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  geometry::TriangleMesh m = compact(*cloud, polys, organized ? o.max_edge_m : 0);
  st.clean_s = seconds_since(t0);
  if (m.triangles.empty()) throw CloudError("point cloud: meshing produced no triangles");
  // Coincident or collinear points (a flat line of pixels) make only zero-area triangles, which
  // the collision scene rejects; nothing is left, as with no triangles (found by fuzzing).
  if (std::none_of(m.triangles.begin(), m.triangles.end(), [&](const Eigen::Vector3i& f) { return geometry::has_area(m, f); }))
    throw CloudError("point cloud: meshing produced only degenerate (zero-area) triangles");
  return m;
}

}  // namespace palpate::perception
