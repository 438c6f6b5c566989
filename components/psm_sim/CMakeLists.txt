# palpate_psm_sim_core: PSM inverse kinematics and joint servo. No DDS.
palpate_add_core_library(palpate_psm_sim_core SOURCES src/psm_arm.cpp PUBLIC_LIBS palpate_robot_model)
palpate_add_unit_test(psm_sim.unit test_psm_sim SOURCES test/test_psm_arm.cpp
  LIBS palpate_psm_sim_core COUNT_ALLOCATIONS)

palpate_add_component(psm_sim SOURCES psm_sim_component.cpp LIBS palpate_psm_sim_core)
