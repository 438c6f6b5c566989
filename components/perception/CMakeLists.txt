# palpate_perception_core: PointCloud2 layouts → points → meshes with PCL. No DDS.
find_package(PCL 1.13 REQUIRED COMPONENTS common filters features search kdtree surface)
palpate_add_core_library(palpate_perception_core SOURCES src/point_cloud.cpp
  PUBLIC_LIBS palpate_geometry ${PCL_LIBRARIES})
target_include_directories(palpate_perception_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
palpate_add_unit_test(perception.unit test_perception SOURCES test/test_point_cloud.cpp
  LIBS palpate_perception_core palpate_collision_core)  # the meshes are checked as collision scenes

palpate_add_component(perception SOURCES perception_component.cpp LIBS palpate_perception_core)

# Sensing benchmark (docs/perception.md): sensor frame → geometry in the loop, per stage, and
# the contact query with and without live-mesh swaps. Not a test: run it by hand.
add_executable(palpate_sensing_bench bench/sensing_bench.cpp)
target_compile_definitions(palpate_sensing_bench PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(palpate_sensing_bench PRIVATE palpate_collision_core palpate_perception_core palpate_sensors_core palpate_framework palpate_msgs)
install(TARGETS palpate_sensing_bench RUNTIME DESTINATION lib/palpate)
