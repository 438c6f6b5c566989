# palpate_teleop_core: the MTM → PSM mapping with clutch. No DDS.
add_library(palpate_teleop_core SHARED src/teleop.cpp)
target_include_directories(palpate_teleop_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(palpate_teleop_core PUBLIC Eigen3::Eigen)
install(TARGETS palpate_teleop_core LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(test_teleop test/test_teleop.cpp)
target_link_libraries(test_teleop PRIVATE palpate_teleop_core GTest::gtest_main)
add_test(NAME teleop.unit COMMAND test_teleop)

palpate_add_component(teleop SOURCES teleop_component.cpp LIBS palpate_teleop_core)
