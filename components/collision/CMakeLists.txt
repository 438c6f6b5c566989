# palpate_collision_core: SPR vs scene mesh with FCL, contact strategies. No DDS.
find_package(fcl REQUIRED)
add_library(palpate_collision_core SHARED src/spr_collision.cpp)
target_include_directories(palpate_collision_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(palpate_collision_core PUBLIC Eigen3::Eigen PRIVATE fcl)
install(TARGETS palpate_collision_core LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(test_collision test/test_spr_collision.cpp)
target_link_libraries(test_collision PRIVATE palpate_collision_core GTest::gtest_main)
add_test(NAME collision.unit COMMAND test_collision)
