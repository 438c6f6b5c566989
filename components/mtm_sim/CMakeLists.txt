# palpate_mtm_sim_core: the simulated MTM plant and the operator's hand. No DDS.
palpate_add_core_library(palpate_mtm_sim_core SOURCES src/mtm_plant.cpp src/command_arbiter.cpp
  PUBLIC_LIBS palpate_robot_model PRIVATE_LIBS yaml-cpp)
palpate_add_unit_test(mtm_sim.unit test_mtm_sim SOURCES test/test_mtm_plant.cpp test/test_command_arbiter.cpp
  LIBS palpate_mtm_sim_core palpate_gravity_id COUNT_ALLOCATIONS)

palpate_add_component(mtm_sim SOURCES mtm_sim_component.cpp LIBS palpate_mtm_sim_core)
