# palpate_collision_core: SPR vs scene mesh with FCL, contact strategies, scene files, the
# live scene the loop queries while meshes arrive. No DDS.
find_package(fcl REQUIRED)
find_package(assimp REQUIRED)
palpate_add_core_library(palpate_collision_core SOURCES src/spr_collision.cpp src/scene_io.cpp src/live_scene.cpp
  PUBLIC_LIBS Eigen3::Eigen PRIVATE_LIBS fcl assimp::assimp yaml-cpp)
palpate_add_unit_test(collision.unit test_collision
  SOURCES test/test_spr_collision.cpp test/test_scene_io.cpp test/test_live_scene.cpp
  LIBS palpate_collision_core COUNT_ALLOCATIONS TIMEOUT 300)

palpate_add_component(collision SOURCES collision_component.cpp LIBS palpate_collision_core)

# Contact-strategy benchmark (docs/experiments/contact_strategies.md): fidelity and speed of
# SprQuery's strategies on meshed analytic surfaces. Not a test: run it by hand.
add_executable(palpate_contact_bench bench/contact_bench.cpp)
target_link_libraries(palpate_contact_bench PRIVATE palpate_collision_core)
install(TARGETS palpate_contact_bench RUNTIME DESTINATION lib/palpate)
