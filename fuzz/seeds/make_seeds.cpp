// fuzz_make_seeds OUT_DIR — the seeds palpate's own writers make, one directory per target:
//   cdr/          every IDL type: a default sample and two filled ones (the registry's
//                 fill_sample, what the interop tests send), serialized
//   point_cloud/  clouds as the depth camera and a recorded-cloud player publish them
//                 (organized and unorganized, FLOAT32 and FLOAT64, extra fields)
//   scene_mesh/   SceneMesh samples as perception and the collision component's announcements
//                 make them, one per contact strategy
//   mcap/         recordings by McapWriter: uncompressed, zstd and lz4 chunks, several chunks
//   compression/  chunk payloads compressed by bag::compress
//   bag_metadata/ metadata.yaml by write_bag_metadata
//   keystore/     the files of a real enclave (create_keystore / create_enclave / write_permissions)
//   cloud_file/   binary PCD and PLY clouds by sensors::save_cloud_file (palpate_record_clouds' writer)
// fuzz/run makes them again before every run, so they follow the IDL and the writers; the
// seeds that are files of the tree (config/, bringup/, the tests' inputs) it copies itself.
#include "fuzz_support.hpp"

#include <palpate/bag/bag_metadata.hpp>
#include <palpate/bag/compression.hpp>
#include <palpate/bag/mcap_writer.hpp>
#include <palpate/framework/pose_msgs.hpp>
#include <palpate/msgs.hpp>
#include <palpate/perception/point_cloud.hpp>
#include <palpate/security/keystore.hpp>
#include <palpate/sensors/cloud_files.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace fs = std::filesystem;
using namespace palpate;

namespace {

std::string g_out;

void write(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(g_out + "/" + target);
  std::ofstream(g_out + "/" + target + "/" + name, std::ios::binary) << bytes;
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class T>
std::string cdr(const T& sample) {
  const dds::TypeSupport& ts = dds::type_support<T>();
  std::string out(ts.serialized_size(&sample), '\0');
  size_t length = 0;
  if (!ts.serialize(&sample, reinterpret_cast<uint8_t*>(out.data()), out.size(), &length))
    throw std::runtime_error(std::string("cannot serialize a ") + ts.dds_name);
  out.resize(length);
  return out;
}

void cdr_seeds() {
  const auto& types = msgs::all_types();
  for (size_t i = 0; i < types.size(); ++i) {
    const dds::TypeSupport& ts = *types[i].support;
    std::string name = ts.ros_name;
    for (char& c : name)
      if (c == '/') c = '_';
    for (int seed = -1; seed < 2; ++seed) {
      dds::DynamicSample s(ts);
      if (seed >= 0) types[i].fill_sample(s.get(), static_cast<uint32_t>(seed));
      std::string bytes(ts.serialized_size(s.get()), '\0');
      size_t length = 0;
      if (!ts.serialize(s.get(), reinterpret_cast<uint8_t*>(bytes.data()), bytes.size(), &length))
        throw std::runtime_error(std::string("cannot serialize a ") + ts.dds_name);
      bytes.resize(length);
      write("cdr", name + "_" + std::to_string(seed + 1), std::string(1, static_cast<char>(i)) + bytes);
    }
  }
}

using PointCloud2 = sensor_msgs::msg::dds_::PointCloud2_;

/// An organized w × h view of a sphere cap 0.3 m in front of the camera (the simulated depth
/// camera's shape of data), FLOAT32 x, y, z (+ rgb if asked).
PointCloud2 organized_cloud(uint32_t w, uint32_t h, bool rgb) {
  PointCloud2 c;
  if (rgb) perception::set_float32_layout(c, {"x", "y", "z", "rgb"}, w, h);
  else perception::set_float32_layout(c, {"x", "y", "z"}, w, h);
  c.header().frame_id("camera_depth_optical_frame");
  const uint32_t step = c.point_step();
  for (uint32_t r = 0; r < h; ++r)
    for (uint32_t i = 0; i < w; ++i) {
      const float x = 0.002f * (static_cast<float>(i) - w / 2.0f), y = 0.002f * (static_cast<float>(r) - h / 2.0f);
      const float z = (i + r) % 7 == 3 ? NAN : 0.3f + 20 * (x * x + y * y);  // a hole now and then
      const float xyz[3] = {x, y, z};
      std::memcpy(&c.data()[(r * w + i) * step], xyz, sizeof xyz);
    }
  return c;
}

/// An unorganized cloud (height 1) of n points on a tilted plane, FLOAT64 x, y, z after an
/// intensity field: the layout a recorded PLY/PCD player may publish.
PointCloud2 unorganized_f64_cloud(uint32_t n) {
  PointCloud2 c;
  c.height(1);
  c.width(n);
  c.point_step(4 + 3 * 8);
  c.row_step(c.point_step() * n);
  c.is_bigendian(false);
  c.is_dense(true);
  const char* names[] = {"intensity", "x", "y", "z"};
  for (int k = 0; k < 4; ++k) {
    sensor_msgs::msg::dds_::PointField_ f;
    f.name(names[k]);
    f.offset(k == 0 ? 0 : 4 + 8 * (k - 1));
    f.datatype(k == 0 ? perception::FLOAT32 : perception::FLOAT64);
    f.count(1);
    c.fields().push_back(f);
  }
  c.data().resize(static_cast<size_t>(c.row_step()));
  for (uint32_t i = 0; i < n; ++i) {
    const double u = 0.004 * (i % 15), v = 0.004 * (i / 15);
    const double xyz[3] = {u, v, 0.3 + 0.2 * u};
    const float intensity = static_cast<float>(i);
    std::memcpy(&c.data()[i * c.point_step()], &intensity, 4);
    std::memcpy(&c.data()[i * c.point_step() + 4], xyz, sizeof xyz);
  }
  return c;
}

void point_cloud_seeds() {
  // Bytes 0-1: the meshing options (point_cloud.cpp); 0x00 0x02: step 1, no binning, smoothing 2.
  write("point_cloud", "organized_16x12", std::string("\x00\x02", 2) + cdr(organized_cloud(16, 12, false)));
  write("point_cloud", "organized_rgb_binned", std::string("\x11\x01", 2) + cdr(organized_cloud(12, 10, true)));
  write("point_cloud", "organized_stable", std::string("\x00\x30", 2) + cdr(organized_cloud(8, 8, false)));
  write("point_cloud", "unorganized_f64", std::string("\x00\x00", 2) + cdr(unorganized_f64_cloud(120)));
  write("point_cloud", "unorganized_filtered", std::string("\x00\xC0", 2) + cdr(unorganized_f64_cloud(60)));
}

using SceneMesh = palpate_msgs::msg::dds_::SceneMesh_;

SceneMesh scene_mesh(const std::string& id, const std::vector<Eigen::Vector3d>& v, const std::vector<Eigen::Vector3i>& t) {
  SceneMesh m;
  m.header().frame_id("PSM1_base");
  m.id(id);
  m.revision(1);
  Eigen::Isometry3d X_SK = Eigen::Isometry3d::Identity();
  X_SK.translation() = Eigen::Vector3d(0, 0, -0.15);
  to_msg(X_SK, m.pose());
  to_msg(v, t, m.mesh());
  return m;
}

void scene_mesh_seeds() {
  // A 5 × 5 grid 1 cm apart (a sensed patch), a tetrahedron (a closed part), a fan with a
  // degenerate triangle (removed by validation).
  std::vector<Eigen::Vector3d> grid;
  std::vector<Eigen::Vector3i> grid_t;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c) grid.emplace_back(0.01 * c, 0.01 * r, 0.002 * ((r * c) % 3));
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      const int a = r * 5 + c;
      grid_t.emplace_back(a, a + 1, a + 6);
      grid_t.emplace_back(a, a + 6, a + 5);
    }
  const std::vector<Eigen::Vector3d> tet = {{0, 0, 0}, {0.02, 0, 0}, {0, 0.02, 0}, {0, 0, 0.02}};
  const std::vector<Eigen::Vector3i> tet_t = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const std::vector<Eigen::Vector3d> fan = {{0, 0, 0}, {0.01, 0, 0}, {0.01, 0.01, 0}, {0.02, 0.02, 0}};
  const std::vector<Eigen::Vector3i> fan_t = {{0, 1, 2}, {0, 2, 3}};
  const std::string meshes[] = {cdr(scene_mesh("sensed", grid, grid_t)), cdr(scene_mesh("organ", tet, tet_t)),
                                cdr(scene_mesh("fan", fan, fan_t))};
  for (int strategy = 0; strategy < 4; ++strategy)
    for (int k = 0; k < 3; ++k)
      write("scene_mesh", "mesh" + std::to_string(k) + "_strategy" + std::to_string(strategy),
            std::string(1, static_cast<char>(strategy)) + meshes[k]);
}

void mcap_seeds(const std::string& tmp) {
  using JointState = sensor_msgs::msg::dds_::JointState_;
  const std::pair<const char*, bag::McapWriterOptions> kinds[] = {
      {"none", {bag::Compression::none, 1 << 20}},
      {"zstd", {bag::Compression::zstd, 1 << 20}},
      {"lz4", {bag::Compression::lz4, 1 << 20}},
      {"zstd_small_chunks", {bag::Compression::zstd, 256}},
  };
  for (const auto& [name, options] : kinds) {
    const std::string path = tmp + "/" + name + ".mcap";
    {
      bag::McapWriter w(path, options);
      const uint16_t js_schema = w.add_schema("sensor_msgs/msg/JointState", "ros2msg",
                                              msgs::ros2msg_schema("sensor_msgs/msg/JointState"));
      const uint16_t js = w.add_channel(js_schema, "/MTMR/measured_js", "cdr",
                                        {{"offered_qos_profiles", bag::offered_qos_profiles_yaml({bag::OfferedQos{}})}});
      const uint16_t b_schema = w.add_schema("std_msgs/msg/Bool", "ros2msg", msgs::ros2msg_schema("std_msgs/msg/Bool"));
      const uint16_t b = w.add_channel(b_schema, "/footpedals/clutch_bool", "cdr", {});
      for (uint32_t k = 0; k < 6; ++k) {
        JointState s;
        msgs::fill_sample(s, k);
        const std::string bytes = cdr(s);
        w.write_message(js, k, 1'000'000'000ull + k * 1'000'000, 1'000'000'000ull + k * 1'000'000,
                        reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
        std_msgs::msg::dds_::Bool_ flag;
        flag.data(k % 2);
        const std::string fb = cdr(flag);
        w.write_message(b, k, 1'000'000'500ull + k * 1'000'000, 0, reinterpret_cast<const uint8_t*>(fb.data()), fb.size());
      }
      w.close();
    }
    write("mcap", name, read(path));
  }
}

void compression_seeds() {
  std::vector<uint8_t> text;
  for (int k = 0; k < 600; ++k) text.push_back(static_cast<uint8_t>("joint state "[k % 12]));
  for (int c = 0; c < 3; ++c) {
    std::vector<uint8_t> packed;
    bag::compress(static_cast<bag::Compression>(c), text, packed);
    std::string seed(1, static_cast<char>(c));
    for (int i = 0; i < 4; ++i) seed += static_cast<char>((text.size() >> (8 * i)) & 0xFF);
    seed.append(packed.begin(), packed.end());
    write("compression", bag::mcap_name(static_cast<bag::Compression>(c)) + std::string(c ? "" : "none"), seed);
  }
}

void bag_metadata_seeds(const std::string& tmp) {
  bag::BagMetadata m;
  m.starting_time_ns = 1'700'000'000'000'000'000ull;
  m.duration_ns = 2'000'000'000ull;
  m.message_count = 12;
  bag::OfferedQos loop;
  loop.reliability = bag::OfferedQos::best_effort;
  loop.deadline_ns = 10'000'000;
  m.topics.push_back({"/MTMR/measured_js", "sensor_msgs/msg/JointState", "cdr", bag::offered_qos_profiles_yaml({loop}), 6});
  m.topics.push_back({"/footpedals/clutch", "sensor_msgs/msg/Joy", "cdr", bag::offered_qos_profiles_yaml({{}, loop}), 6});
  m.files.push_back({"run_0.mcap", m.starting_time_ns, m.duration_ns, 12});
  bag::write_bag_metadata(tmp + "/metadata.yaml", m);
  write("bag_metadata", "recorded", read(tmp + "/metadata.yaml"));
}

void keystore_seeds(const std::string& tmp) {
  // Enclave names as the keystore target's (fuzz/targets/keystore.cpp), so the permissions'
  // subject matches there; byte 0 as that target reads it.
  const std::string ks = tmp + "/keystore";
  security::create_keystore(ks);
  security::create_enclave(ks, "/fuzz/plain");
  security::write_permissions(ks, "/fuzz/plain", {{"rt/MTMR/measured_js"}, {"rt/MTMR/servo_jf"}});
  const security::EnclaveFiles f = security::enclave_files(security::enclave_dir(ks, "/fuzz/plain"));
  const std::string dir = security::enclave_dir(ks, "/fuzz/plain");
  const std::pair<int, std::string> files[] = {
      {0, f.identity_ca}, {1, f.cert}, {2, f.key}, {3, f.permissions_ca}, {4, f.governance}, {5, f.permissions},
      {6, ks + "/enclaves/governance.xml"}, {7, dir + "/permissions.xml"}};
  const char* names[] = {"identity_ca", "cert", "key", "permissions_ca", "governance_p7s", "permissions_p7s",
                         "governance_xml", "permissions_xml"};
  for (const auto& [k, path] : files) write("keystore", names[k], std::string(1, static_cast<char>(k)) + read(path));
}

void cloud_file_seeds(const std::string& tmp) {
  // Byte 0 as cloud_file.cpp reads it: even .pcd, odd .ply. An organized 6 × 4 view of a
  // tilted plane with one hole.
  std::vector<float> xyz;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 6; ++c) {
      const bool hole = r == 2 && c == 3;
      xyz.insert(xyz.end(), {0.002f * c, 0.002f * r, hole ? NAN : 0.3f + 0.001f * c});
    }
  for (const auto& [ext, byte] : {std::pair<const char*, char>{"pcd", 0}, {"ply", 1}}) {
    const std::string path = tmp + "/cloud." + ext;
    sensors::save_cloud_file(path, xyz, 6, 4);
    write("cloud_file", std::string("binary_") + ext, std::string(1, byte) + read(path));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds OUT_DIR\n";
    return 2;
  }
  g_out = argv[1];
  const std::string tmp = fuzz::scratch_dir();
  try {
    cdr_seeds();
    point_cloud_seeds();
    scene_mesh_seeds();
    mcap_seeds(tmp);
    compression_seeds();
    bag_metadata_seeds(tmp);
    keystore_seeds(tmp);
    cloud_file_seeds(tmp);
  } catch (const std::exception& e) {
    std::cerr << "fuzz_make_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
