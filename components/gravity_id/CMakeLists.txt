# palpate_gravity_id: gravity parameter identification (eq. 10–12) and the calibration procedure. No DDS.
add_library(palpate_gravity_id SHARED src/gravity_id.cpp)
target_include_directories(palpate_gravity_id PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(palpate_gravity_id PUBLIC palpate_robot_model PRIVATE yaml-cpp)
install(TARGETS palpate_gravity_id LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(test_gravity_id test/test_gravity_id.cpp)
target_compile_definitions(test_gravity_id PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_gravity_id PRIVATE palpate_gravity_id palpate_mtm_sim_core GTest::gtest_main)
add_test(NAME gravity_id.unit COMMAND test_gravity_id)
set_tests_properties(gravity_id.unit PROPERTIES TIMEOUT 300)

add_executable(palpate_identify_gravity identify_main.cpp)
target_compile_definitions(palpate_identify_gravity PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(palpate_identify_gravity PRIVATE palpate_gravity_id palpate_mtm_sim_core palpate_dds palpate_msgs)
install(TARGETS palpate_identify_gravity RUNTIME DESTINATION lib/palpate)
