// Scene files (YAML): geometry::load_scene_file as the collision component reads its `scene`
// parameter — the YAML parse, the keys, ids, poses and scales, then each part's mesh file
// (load_mesh_file, the mesh_file target's path) resolved against the data root.
//
// Input: the scene file. Its parts name files in a root made at start-up: the shipped mesh
// names (scene_meshes/organ_dome.ply, rib_bar.stl, wall_plate.obj, as small meshes of the same
// formats, so the shipped scene files are seeds) and tri.obj, tet.stl, quad.ply, empty.stl.
// Allowed: geometry::MeshError naming the file and key. Checked: the parts that come out have
// distinct ids, triangles and finite poses.
#include "fuzz_support.hpp"

#include <palpate/geometry/scene_io.hpp>

#include <filesystem>
#include <set>

namespace {
std::string g_root;

void put(const std::string& rel, const std::string& text) {
  const std::filesystem::path p = std::filesystem::path(g_root) / rel;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  palpate::fuzz::child_sanitizer_init();
  g_root = palpate::fuzz::scratch_dir() + "/root";
  const std::string tri_obj = "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nf 1 2 3\n";
  const std::string tet_stl =
      "solid tet\n"
      "facet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 0.01 0\nvertex 0.01 0 0\nendloop\nendfacet\n"
      "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 0.01 0 0\nvertex 0 0 0.01\nendloop\nendfacet\n"
      "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 0.01\nvertex 0 0.01 0\nendloop\nendfacet\n"
      "facet normal 1 1 1\nouter loop\nvertex 0.01 0 0\nvertex 0 0.01 0\nvertex 0 0 0.01\nendloop\nendfacet\n"
      "endsolid tet\n";
  const std::string quad_ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n0.01 0 0\n0.01 0.01 0\n0 0.01 0\n3 0 1 2\n3 0 2 3\n";
  put("tri.obj", tri_obj);
  put("tet.stl", tet_stl);
  put("quad.ply", quad_ply);
  put("empty.stl", "");
  put("scene_meshes/organ_dome.ply", quad_ply);
  put("scene_meshes/rib_bar.stl", tet_stl);
  put("scene_meshes/wall_plate.obj", tri_obj);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = palpate::fuzz::write_scratch("scene.yaml", data, size);
  palpate::geometry::MeshLoadLimits limits;
  limits.max_seconds = 2;
  limits.max_bytes = size_t(512) << 20;
  try {
    const auto parts = palpate::geometry::load_scene_file(path, g_root, limits);
    std::set<std::string> ids;
    for (const auto& p : parts) {
      if (!ids.insert(p.id).second) palpate::fuzz::finding("load_scene_file returned the id '" + p.id + "' twice");
      if (p.mesh.triangles.empty()) palpate::fuzz::finding("part '" + p.id + "' has no triangles");
      if (!p.X_SK.matrix().allFinite()) palpate::fuzz::finding("part '" + p.id + "' has a non-finite pose");
    }
  } catch (const palpate::geometry::MeshError&) {
  } catch (...) {
    palpate::fuzz::unexpected_exception("geometry::load_scene_file");
  }
  palpate::fuzz::child_sanitizer_check();
  return 0;
}
