# palpate_collision_core: SPR vs scene mesh with FCL, contact strategies. No DDS.
find_package(fcl REQUIRED)
palpate_add_core_library(palpate_collision_core SOURCES src/spr_collision.cpp
  PUBLIC_LIBS Eigen3::Eigen PRIVATE_LIBS fcl)
palpate_add_unit_test(collision.unit test_collision SOURCES test/test_spr_collision.cpp LIBS palpate_collision_core)
