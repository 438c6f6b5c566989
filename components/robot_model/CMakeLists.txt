# palpate_robot_model: kinematics and dynamics of serial arms from URDF (Orocos KDL). No DDS.
palpate_add_core_library(palpate_robot_model SOURCES src/robot_model.cpp
  PUBLIC_LIBS Eigen3::Eigen ${orocos_kdl_LIBRARIES} PRIVATE_LIBS urdfdom::urdfdom_model)
target_include_directories(palpate_robot_model SYSTEM PUBLIC ${orocos_kdl_INCLUDE_DIRS})

# The allocation counter is shared by every "does not allocate" test.
add_library(palpate_alloc_counter STATIC test/alloc_counter.cpp)
target_include_directories(palpate_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/test)

palpate_add_unit_test(robot_model.unit test_robot_model SOURCES test/test_robot_model.cpp
  LIBS palpate_robot_model COUNT_ALLOCATIONS)
