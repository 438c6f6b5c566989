# palpate_geometry: the triangle mesh the layers above share (perception makes meshes, the
# depth camera renders them, collision queries them), its validation, and mesh and scene
# files (assimp, yaml-cpp). No FCL, no DDS.
find_package(assimp REQUIRED)
palpate_add_core_library(palpate_geometry SOURCES src/triangle_mesh.cpp src/scene_io.cpp
  PUBLIC_LIBS Eigen3::Eigen PRIVATE_LIBS assimp::assimp yaml-cpp)
palpate_add_unit_test(geometry.unit test_geometry SOURCES test/test_scene_io.cpp LIBS palpate_geometry TIMEOUT 120)
