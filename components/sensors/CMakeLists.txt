# palpate_sensors_core: simulated sensors (Embree ray casting) and recorded clouds (PCD read by
# palpate's own reader, src/pcd_reader.hpp says why; PLY through PCL io; both written by PCL io).
# No DDS.
find_package(embree 3 REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
palpate_add_core_library(palpate_sensors_core SOURCES src/depth_camera.cpp src/cloud_files.cpp src/pcd_reader.cpp
  PUBLIC_LIBS palpate_geometry palpate_perception_core PRIVATE_LIBS embree ${PCL_IO_LIBRARIES})
palpate_add_unit_test(sensors.unit test_sensors SOURCES test/test_depth_camera.cpp test/test_cloud_files.cpp
  LIBS palpate_sensors_core palpate_perception_core palpate_collision_core ${PCL_IO_LIBRARIES} TIMEOUT 300)

palpate_add_component(sensors SOURCES depth_camera_component.cpp cloud_player_component.cpp LIBS palpate_sensors_core)

add_executable(palpate_record_clouds tools/record_clouds.cpp)
find_package(CLI11 REQUIRED)
target_link_libraries(palpate_record_clouds PRIVATE palpate_sensors_core palpate_base CLI11::CLI11)
install(TARGETS palpate_record_clouds RUNTIME DESTINATION bin)

# The player's default recording, rendered at build time (deterministic, seeded): the
# default scene seen from above for one 4 s breath of ±1.5 mm at 10 Hz, no random dropouts
# (so the sensed mesh keeps its topology from frame to frame and collision refits its BVH).
# Rendered into the build tree's data directory (found like the installed one).
set(breathing_dir ${PALPATE_BUILD_DATA_DIR}/recordings/organ_breathing)
add_custom_command(OUTPUT ${breathing_dir}/cloud_0039.pcd
  COMMAND palpate_record_clouds --out ${breathing_dir} --frames 40 --rate_hz 10 --breathe_m 0.0015 --period_s 4
          --xyz 0 0 -0.02 --dropout 0
  DEPENDS palpate_record_clouds ${PROJECT_SOURCE_DIR}/config/scenes/default.yaml
  COMMENT "rendering the recording organ_breathing" VERBATIM)
add_custom_target(palpate_recordings ALL DEPENDS ${breathing_dir}/cloud_0039.pcd)
install(DIRECTORY ${breathing_dir} DESTINATION share/palpate/recordings)
