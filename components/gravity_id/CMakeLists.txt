# palpate_gravity_id: gravity parameter identification (eq. 10–12) and the calibration procedure. No DDS.
palpate_add_core_library(palpate_gravity_id SOURCES src/gravity_id.cpp
  PUBLIC_LIBS palpate_robot_model PRIVATE_LIBS yaml-cpp)
palpate_add_unit_test(gravity_id.unit test_gravity_id SOURCES test/test_gravity_id.cpp
  LIBS palpate_gravity_id palpate_mtm_sim_core palpate_base TIMEOUT 300)

find_package(CLI11 REQUIRED)
add_executable(palpate_identify_gravity identify_main.cpp)
target_link_libraries(palpate_identify_gravity PRIVATE palpate_gravity_id palpate_mtm_sim_core palpate_dds palpate_msgs palpate_base CLI11::CLI11)
install(TARGETS palpate_identify_gravity RUNTIME DESTINATION lib/palpate)
