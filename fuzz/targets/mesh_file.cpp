// Mesh files: geometry::load_mesh_file as a scene file's part or a sensor's mesh reaches it —
// the in-process checks (regular file, size, the PLY header and body-size check) and then the
// palpate_mesh_loader child (assimp under an address-space, CPU and wall-clock limit; built
// here with UndefinedBehaviorSanitizer), the parent's reading of its answer, the weld and the
// degenerate-mesh check.
//
// Input: byte 0 picks the file's extension (.stl, .obj, .ply), the rest is the file.
// Allowed: geometry::MeshError (a named error: unreadable, a limit passed, the loader killed).
// A finding: any other exception, a sanitizer report in this process, or one from the child
// (fuzz_support.hpp: child_sanitizer_check).
#include "fuzz_support.hpp"

#include <palpate/geometry/scene_io.hpp>

namespace {
const char* const kExtensions[] = {"stl", "obj", "ply"};
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  palpate::fuzz::child_sanitizer_init();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string path =
      palpate::fuzz::write_scratch(std::string("mesh.") + kExtensions[data[0] % 3], data + 1, size - 1);
  palpate::geometry::MeshLoadLimits limits;
  limits.max_seconds = 2;           // the collision component's mesh_load_max_s allows 0.1 s to 600 s
  limits.max_bytes = size_t(512) << 20;
  try {
    const palpate::geometry::TriangleMesh mesh = palpate::geometry::load_mesh_file(path, 1.0, 1e-7, limits);
    if (mesh.triangles.empty()) palpate::fuzz::finding("load_mesh_file returned a mesh without triangles");
  } catch (const palpate::geometry::MeshError&) {
  } catch (...) {
    palpate::fuzz::unexpected_exception("geometry::load_mesh_file");
  }
  palpate::fuzz::child_sanitizer_check();
  return 0;
}
