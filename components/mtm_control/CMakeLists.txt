# palpate_mtm_control_core: stiffness control with gravity compensation (eq. 13) + safety. No DDS.
add_library(palpate_mtm_control_core SHARED src/stiffness_controller.cpp)
target_include_directories(palpate_mtm_control_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(palpate_mtm_control_core PUBLIC palpate_robot_model)
install(TARGETS palpate_mtm_control_core LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(test_mtm_control test/test_stiffness_controller.cpp)
target_compile_definitions(test_mtm_control PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_mtm_control PRIVATE palpate_mtm_control_core GTest::gtest_main
                      -Wl,--whole-archive palpate_alloc_counter -Wl,--no-whole-archive)
add_test(NAME mtm_control.unit COMMAND test_mtm_control)

palpate_add_component(mtm_control SOURCES mtm_control_component.cpp LIBS palpate_mtm_control_core palpate_gravity_id)
