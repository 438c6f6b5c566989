# palpate_perception_core: PointCloud2 layouts → points → meshes with PCL. No DDS.
find_package(PCL 1.13 REQUIRED COMPONENTS common filters features search kdtree surface)
palpate_add_core_library(palpate_perception_core SOURCES src/point_cloud.cpp
  PUBLIC_LIBS palpate_geometry ${PCL_LIBRARIES})
target_include_directories(palpate_perception_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
palpate_add_unit_test(perception.unit test_perception SOURCES test/test_point_cloud.cpp
  LIBS palpate_perception_core palpate_collision_core)  # the meshes are checked as collision scenes

palpate_add_component(perception SOURCES perception_component.cpp LIBS palpate_perception_core)
