# palpate_mtm_sim_core: the simulated MTM plant and the operator's hand. No DDS.
add_library(palpate_mtm_sim_core SHARED src/mtm_plant.cpp)
target_include_directories(palpate_mtm_sim_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(palpate_mtm_sim_core PUBLIC palpate_robot_model PRIVATE yaml-cpp)
install(TARGETS palpate_mtm_sim_core LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(test_mtm_sim test/test_mtm_plant.cpp)
target_compile_definitions(test_mtm_sim PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_mtm_sim PRIVATE palpate_mtm_sim_core GTest::gtest_main
                      -Wl,--whole-archive palpate_alloc_counter -Wl,--no-whole-archive)
add_test(NAME mtm_sim.unit COMMAND test_mtm_sim)

palpate_add_component(mtm_sim SOURCES mtm_sim_component.cpp LIBS palpate_mtm_sim_core)
