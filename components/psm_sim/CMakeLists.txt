# palpate_psm_sim_core: PSM inverse kinematics and joint servo. No DDS.
add_library(palpate_psm_sim_core SHARED src/psm_arm.cpp)
target_include_directories(palpate_psm_sim_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(palpate_psm_sim_core PUBLIC palpate_robot_model)
install(TARGETS palpate_psm_sim_core LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(test_psm_sim test/test_psm_arm.cpp)
target_compile_definitions(test_psm_sim PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_psm_sim PRIVATE palpate_psm_sim_core GTest::gtest_main
                      -Wl,--whole-archive palpate_alloc_counter -Wl,--no-whole-archive)
add_test(NAME psm_sim.unit COMMAND test_psm_sim)

palpate_add_component(psm_sim SOURCES psm_sim_component.cpp LIBS palpate_psm_sim_core)
