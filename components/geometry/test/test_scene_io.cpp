// Scene files and mesh files: the shipped scene loads, each format loads and welds, and
// every kind of bad input is a MeshError naming the file.
#include <palpate/base/data_path.hpp>
#include <palpate/geometry/scene_io.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>

#include <unistd.h>

using namespace palpate::geometry;

namespace {
const std::string kRoot = palpate::data_dir();

std::string write_temp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / ("palpate_scene_io_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

void expect_mesh_error(const std::function<void()>& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no MeshError (expected one mentioning '" << fragment << "')";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(SceneIo, TheShippedMeshesLoadWeldedAndClosed) {
  const TriangleMesh organ = load_mesh_file(kRoot + "/scene_meshes/organ_dome.ply");
  EXPECT_EQ(organ.triangles.size(), 10332u);
  EXPECT_EQ(organ.vertices.size(), 5168u);
  // STL stores three vertices per facet; welding must restore the shared ones (a closed
  // mesh has V − E + F = 2, i.e. V = F/2 + 2).
  const TriangleMesh rib = load_mesh_file(kRoot + "/scene_meshes/rib_bar.stl");
  EXPECT_EQ(rib.triangles.size(), 1938u);
  EXPECT_EQ(rib.vertices.size(), rib.triangles.size() / 2 + 2);
  const TriangleMesh wall = load_mesh_file(kRoot + "/scene_meshes/wall_plate.obj");
  EXPECT_EQ(wall.triangles.size(), 800u);
  EXPECT_EQ(wall.vertices.size(), 441u);
  // Every mesh is valid without repairs.
  TriangleMesh copy = organ;
  EXPECT_EQ(validate(copy).degenerate_removed, 0u);
  copy = rib;
  EXPECT_EQ(validate(copy).degenerate_removed, 0u);
}

TEST(SceneIo, SceneFilePlacesPartsAndMergeKeepsTheirIndices) {
  const auto parts = load_scene_file(kRoot + "/config/scenes/default.yaml", kRoot);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].id, "organ");
  EXPECT_NEAR(parts[0].X_SK.translation().z(), -0.152, 1e-12);
  const TriangleMesh all = merge(parts);
  EXPECT_EQ(all.triangles.size(), parts[0].mesh.triangles.size() + parts[1].mesh.triangles.size());
  ASSERT_EQ(all.part.size(), all.triangles.size());
  EXPECT_EQ(all.part.front(), 0);
  EXPECT_EQ(all.part.back(), 1);
  // The organ's top (its +z pole) is at z = -0.132 m in S.
  double top = -1;
  for (size_t i = 0; i < parts[0].mesh.vertices.size(); ++i) top = std::max(top, all.vertices[i].z());
  EXPECT_NEAR(top, -0.132, 1e-6);
  // rpy and scale are applied.
  const std::string f = write_temp("turned.yaml", "meshes:\n  - id: w\n    file: " + kRoot +
                                                      "/scene_meshes/wall_plate.obj\n    xyz: [1, 0, 0]\n"
                                                      "    rpy: [1.5707963267948966, 0, 0]\n    scale: 2\n");
  const auto turned = load_scene_file(f, kRoot);
  const TriangleMesh m = merge(turned);
  for (const auto& v : m.vertices) ASSERT_NEAR(v.y(), 0.0, 1e-9);  // the plate now stands in x–z
  double xmax = -1;
  for (const auto& v : m.vertices) xmax = std::max(xmax, v.x());
  EXPECT_NEAR(xmax, 1.1, 1e-6);  // half-width 0.05 m scaled by 2, shifted by 1 m
}

TEST(SceneIo, BadMeshFilesAreNamedErrors) {
  expect_mesh_error([] { load_mesh_file("/nonexistent/organ.stl"); }, "no such mesh file");
  const std::string empty = write_temp("empty.stl", "");
  expect_mesh_error([&] { load_mesh_file(empty); }, "empty.stl: empty mesh file");
  const std::string garbage = write_temp("garbage.ply", "ply\nformat ascii 1.0\nelement vertex 3\nthis is not a ply file\n");
  expect_mesh_error([&] { load_mesh_file(garbage); }, "garbage.ply: PLY header has no end_header");
  const std::string truncated = write_temp("truncated.ply",
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n");
  expect_mesh_error([&] { load_mesh_file(truncated); }, "truncated.ply: PLY body has 2 lines, the header declares 4");
  const std::string short_binary = write_temp("short.ply",
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0123456789");
  expect_mesh_error([&] { load_mesh_file(short_binary); }, "short.ply: PLY body is 10 bytes");
  std::string stl(80, ' ');
  stl += std::string("\x64\x00\x00\x00", 4) + "short";  // claims 100 facets, holds 5 bytes
  const std::string short_stl = write_temp("short.stl", stl);
  expect_mesh_error([&] { load_mesh_file(short_stl); }, "short.stl");
  const std::string no_faces = write_temp("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expect_mesh_error([&] { load_mesh_file(no_faces); }, "points.obj");
  const std::string bad_index = write_temp("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  // assimp rejects or drops the face; either way no crash and no silent bad triangle.
  try {
    TriangleMesh m = load_mesh_file(bad_index);
    EXPECT_THROW(validate(m), MeshError);
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_index.obj"), std::string::npos);
  }
  expect_mesh_error([&] { load_mesh_file(kRoot + "/scene_meshes/wall_plate.obj", 0.0); }, "scale");
}

TEST(SceneIo, BadSceneFilesAreNamedErrors) {
  expect_mesh_error([] { load_scene_file("/nonexistent/scene.yaml", "/"); }, "cannot read scene file");
  const std::string obj = kRoot + "/scene_meshes/wall_plate.obj";
  expect_mesh_error([&] { load_scene_file(write_temp("s1.yaml", "mesh: []\n"), kRoot); }, "unknown key 'mesh'");
  expect_mesh_error([&] { load_scene_file(write_temp("s2.yaml", "meshes: []\n"), kRoot); }, "'meshes' is empty");
  expect_mesh_error([&] { load_scene_file(write_temp("s3.yaml", "meshes:\n  - id: a\n    file: " + obj + "\n    xyz: [0, 0]\n"), kRoot); },
                    "meshes[0].xyz must be a list of 3 numbers");
  expect_mesh_error([&] { load_scene_file(write_temp("s4.yaml", "meshes:\n  - id: a\n    file: " + obj + "\n    colour: red\n"), kRoot); },
                    "unknown key 'colour'");
  expect_mesh_error([&] { load_scene_file(write_temp("s5.yaml", "meshes:\n  - id: a\n    file: " + obj + "\n  - id: a\n    file: " + obj + "\n"), kRoot); },
                    "duplicate id 'a'");
  expect_mesh_error([&] { load_scene_file(write_temp("s6.yaml", "meshes:\n  - id: a\n    file: nothere.stl\n"), kRoot); },
                    "nothere.stl: no such mesh file");
  expect_mesh_error([&] { load_scene_file(write_temp("s7.yaml", "meshes:\n  - id: a\n    file: " + obj + "\n    xyz: [0, x, 0]\n"), kRoot); },
                    "meshes[0]");
  // fuzz/regressions/scene_file/mapping_as_key (found by fuzz_scene_file): a mapping as a key
  // escaped as yaml-cpp's bad conversion, naming neither the file nor the key.
  expect_mesh_error([&] { load_scene_file(write_temp("s8.yaml", "? id: organ\n"), kRoot); }, "s8.yaml: a key that is not a name");
  expect_mesh_error([&] { load_scene_file(write_temp("s9.yaml", "meshes:\n  - {? [a]: 1, id: a, file: " + obj + "}\n"), kRoot); },
                    "s9.yaml: meshes[0]: a key that is not a name");
}

TEST(SceneIo, WeldMergesCoincidentVerticesOnly) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.5, 1e-3}};
  m.triangles = {{0, 1, 2}, {3, 5, 4}};
  weld(m, 1e-7);
  EXPECT_EQ(m.vertices.size(), 5u);
  EXPECT_EQ(m.triangles[1](0), 1);
  EXPECT_EQ(m.triangles[1](2), 2);
}

TEST(SceneIo, FarVerticesAreNotWeldedIntoOneCell) {
  // fuzz/regressions/mesh_file/far_vertices_stl (found by fuzz_mesh_file): a binary STL facet
  // with vertices 1e30 m out. Their weld cells were past long long's range (llround gave the
  // same cell to all of them, and the cell's hash overflowed a signed product); the facet
  // collapsed into one degenerate triangle.
  std::string stl = "palpate: one facet far out";
  stl.resize(80, ' ');
  const uint32_t facets = 1;
  const float facet[12] = {0, 0, 1, 1e30f, 0, 0, 2e30f, 0, 0, 1e30f, 1e30f, 0};
  stl.append(reinterpret_cast<const char*>(&facets), 4).append(reinterpret_cast<const char*>(facet), sizeof facet);
  stl.append(2, '\0');
  const TriangleMesh m = load_mesh_file(write_temp("far_vertices.stl", stl));
  EXPECT_EQ(m.vertices.size(), 3u);
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_TRUE(has_area(m, m.triangles[0]));
}
