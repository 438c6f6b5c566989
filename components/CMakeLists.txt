# Libraries first, then components, then the container that links them all.
add_subdirectory(dds)
add_subdirectory(framework)
add_subdirectory(robot_model)
add_subdirectory(mtm_sim)
add_subdirectory(gravity_id)
add_subdirectory(examples)
add_subdirectory(container)
add_subdirectory(cli)
