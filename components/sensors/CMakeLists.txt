# palpate_sensors_core: simulated sensors (Embree ray casting). No DDS.
find_package(embree 3 REQUIRED)
palpate_add_core_library(palpate_sensors_core SOURCES src/depth_camera.cpp
  PUBLIC_LIBS palpate_collision_core PRIVATE_LIBS embree)
palpate_add_unit_test(sensors.unit test_sensors SOURCES test/test_depth_camera.cpp
  LIBS palpate_sensors_core palpate_perception_core TIMEOUT 300)

palpate_add_component(sensors SOURCES depth_camera_component.cpp LIBS palpate_sensors_core)
