# palpate_robot_model: kinematics and dynamics of serial arms from URDF (Orocos KDL). No DDS.
add_library(palpate_robot_model SHARED src/robot_model.cpp)
target_include_directories(palpate_robot_model PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(palpate_robot_model SYSTEM PUBLIC ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(palpate_robot_model PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES} PRIVATE urdfdom::urdfdom_model)
install(TARGETS palpate_robot_model LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The allocation counter is shared by every "does not allocate" test.
add_library(palpate_alloc_counter STATIC test/alloc_counter.cpp)
target_include_directories(palpate_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/test)

add_executable(test_robot_model test/test_robot_model.cpp)
target_compile_definitions(test_robot_model PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Link the counter as an object file so its malloc interposes for the whole binary.
target_link_libraries(test_robot_model PRIVATE palpate_robot_model GTest::gtest_main
                      -Wl,--whole-archive palpate_alloc_counter -Wl,--no-whole-archive)
add_test(NAME robot_model.unit COMMAND test_robot_model)
