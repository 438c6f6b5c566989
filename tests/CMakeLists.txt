# Integration tests over loopback DDS. Each test picks its own DDS domain so they can run
# in parallel (ctest -j).
add_executable(interop_peer interop/interop_peer.cpp)
target_link_libraries(interop_peer PRIVATE palpate_dds palpate_msgs)

add_test(NAME interop.type_roundtrip
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/interop/test_roundtrip.py
                 $<TARGET_FILE:interop_peer>)
set_tests_properties(interop.type_roundtrip PROPERTIES TIMEOUT 180)

add_test(NAME launcher.unit
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/launcher/test_launcher.py)
set_tests_properties(launcher.unit PROPERTIES TIMEOUT 120)

add_test(NAME graph.launch_and_cli
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/graph/test_graph.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate>)
set_tests_properties(graph.launch_and_cli PROPERTIES TIMEOUT 180)

add_executable(raw_cyclone_echo interop/raw_cyclone_echo.c)
target_link_libraries(raw_cyclone_echo PRIVATE palpate_msgs_c)
add_executable(raw_cyclone_cloud interop/raw_cyclone_cloud.c)
target_link_libraries(raw_cyclone_cloud PRIVATE palpate_msgs_c m)
add_test(NAME interop.third_party_raw_cyclone
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/interop/test_third_party.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate> $<TARGET_FILE:raw_cyclone_echo>
                 $<TARGET_FILE:raw_cyclone_cloud>)
set_tests_properties(interop.third_party_raw_cyclone PROPERTIES TIMEOUT 180)

add_test(NAME graph.shared_memory_cleanup
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/graph/test_shared_memory.py
                 $<TARGET_FILE:palpate_container>)
# It checks /dev/shm as a whole, so no other Fast DDS shared-memory user may run beside it.
set_tests_properties(graph.shared_memory_cleanup PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)

add_test(NAME master.calibration_over_dds
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/master/test_calibration_dds.py
                 $<TARGET_FILE:palpate_identify_gravity> $<TARGET_FILE:palpate_container>)
set_tests_properties(master.calibration_over_dds PROPERTIES TIMEOUT 240)

add_test(NAME master.dynamics_over_dds
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/master/test_dynamics_dds.py
                 $<TARGET_FILE:palpate_identify_dynamics> $<TARGET_FILE:palpate_container>)
# Serial: mtm_sim's physics follows the wall clock (wall_clock_physics), and beside another
# test its samples come late enough to spoil the fit (7.75 % against 0.71 % once).
set_tests_properties(master.dynamics_over_dds PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

get_property(palpate_component_libs GLOBAL PROPERTY PALPATE_COMPONENT_LIBS)
set(joint_state_pubsub_for_tests ${CMAKE_BINARY_DIR}/idl_gen/fastdds/sensor_msgs/msg/JointStatePubSubTypes.cxx)
set_source_files_properties(${joint_state_pubsub_for_tests} PROPERTIES GENERATED TRUE)
# A GoogleTest binary that runs registered components over loopback DDS (tests/common helpers).
function(palpate_add_component_test test_name exe source)
  add_executable(${exe} ${source})
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
  target_link_libraries(${exe} PRIVATE palpate_framework GTest::gtest_main
                        -Wl,--no-as-needed ${palpate_component_libs} -Wl,--as-needed)
  add_test(NAME ${test_name} COMMAND ${exe})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 120)
endfunction()

add_executable(test_mtm_components master/test_mtm_components.cpp master/raw_fastdds_relay.cpp ${joint_state_pubsub_for_tests})
add_dependencies(test_mtm_components palpate_msgs)
target_include_directories(test_mtm_components PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(test_mtm_components PRIVATE palpate_framework palpate_gravity_id GTest::gtest_main fastrtps
                      -Wl,--whole-archive palpate_alloc_counter -Wl,--no-whole-archive
                      -Wl,--no-as-needed ${palpate_component_libs} -Wl,--as-needed)
add_test(NAME master.components COMMAND test_mtm_components)
set_tests_properties(master.components PROPERTIES TIMEOUT 120)

add_test(NAME slave.teleop_chain
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/slave/test_teleop_chain.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate>)
set_tests_properties(slave.teleop_chain PROPERTIES TIMEOUT 180)

# The whole closed loop, launched and recorded like the demo (four graphs, one after the other).
add_test(NAME slave.closed_loop
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/slave/test_closed_loop.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate_monitor>)
set_tests_properties(slave.closed_loop PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
add_test(NAME slave.sensor_swap
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/slave/test_sensor_swap.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate_monitor>)
set_tests_properties(slave.sensor_swap PROPERTIES TIMEOUT 200 RUN_SERIAL TRUE)

# Both hands (issue 12): two MTM/PSM pairs in one graph, one monitor per pair; pair 2's
# own clutch (palpate topic pub), then its processes frozen and killed, while pair 1 is
# measured (domain 226). Serial: it measures rates.
add_test(NAME slave.two_pairs
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/slave/test_two_pairs.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate_monitor> $<TARGET_FILE:palpate>)
set_tests_properties(slave.two_pairs PROPERTIES TIMEOUT 240 RUN_SERIAL TRUE)

# The shaft's spheres in the closed loop (issue 12): the shaft against a port rib pushes the
# hand away, the tip alone on the same path feels nothing (domain 230). Serial: forces.
add_test(NAME slave.shaft_closed_loop
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/slave/test_shaft_closed_loop.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate_monitor>)
set_tests_properties(slave.shaft_closed_loop PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)

# Transparency (issue 13): the felt force against the ideal force of the same tool path on
# the exact surfaces, one closed-loop run of the probing scenario (domain 96). Serial: forces.
# Debian's interpreter, as the tools use: it has python3-numpy (a pyenv python on PATH may not).
add_test(NAME slave.transparency
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/slave/test_transparency.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate_monitor>)
set_tests_properties(slave.transparency PROPERTIES TIMEOUT 240 RUN_SERIAL TRUE)

palpate_add_component_test(slave.collision_component test_collision_component slave/test_collision_component.cpp)
# The loop-path allocation test: the malloc counter.
target_link_libraries(test_collision_component PRIVATE palpate_robot_model
                      -Wl,--whole-archive palpate_alloc_counter -Wl,--no-whole-archive)
palpate_add_component_test(slave.collision_bounds test_collision_bounds slave/test_collision_bounds.cpp)
target_link_libraries(test_collision_bounds PRIVATE palpate_geometry)

add_test(NAME graph.bringup_graphs
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/graph/test_bringup_graphs.py $<TARGET_FILE:palpate_container>)
set_tests_properties(graph.bringup_graphs PROPERTIES TIMEOUT 180)
# The topic tables in docs/ against the declarations (tools/update_graph_docs.py rewrites them).
add_test(NAME graph.docs_tables
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/graph/test_graph_docs.py $<TARGET_FILE:palpate_container>)
set_tests_properties(graph.docs_tables PROPERTIES TIMEOUT 180)

palpate_add_component_test(perception.component test_perception_component perception/test_perception_component.cpp)
target_link_libraries(test_perception_component PRIVATE palpate_perception_core)

# The install stands on its own: a copy of it runs the closed loop with the checkout's data
# and the original install hidden (a mount namespace of the test's own).
add_test(NAME install.relocated
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/install/test_relocated_install.py
                 ${CMAKE_INSTALL_PREFIX} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.relocated PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)

add_test(NAME graph.realtime
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/graph/test_realtime.py $<TARGET_FILE:palpate_container>
                 $<TARGET_FILE:palpate_monitor>)
set_tests_properties(graph.realtime PROPERTIES TIMEOUT 120)
add_test(NAME graph.describe
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/graph/test_describe.py $<TARGET_FILE:palpate_container>)
set_tests_properties(graph.describe PROPERTIES TIMEOUT 120)

# The live view (issue 10): Foxglove's client and headless Chromium against a running loop.
add_test(NAME view.live
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/view/test_view_live.py
                 $<TARGET_FILE:palpate_container> ${PROJECT_SOURCE_DIR}/tests/checkers)
set_tests_properties(view.live PROPERTIES TIMEOUT 240 RUN_SERIAL TRUE)

# A run recorded like the demo records it, and its run folder made again from the recording.
add_test(NAME record.run_folder
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/record/test_run_recording.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate> $<TARGET_FILE:palpate_monitor>)
set_tests_properties(record.run_folder PROPERTIES TIMEOUT 240)

# Across hosts (issue 11): the loop on three network namespaces the test makes (console,
# patient side, monitor; tools/hosts.py), its topics, recording and view from the monitor host,
# then one press under each impairment of the links (nftables loss; delay, jitter, duplication
# and reordering from palpate_netem on an iptables NFQUEUE). Serial: it measures rates.
find_package(PkgConfig REQUIRED)
pkg_check_modules(NETFILTER_QUEUE REQUIRED IMPORTED_TARGET libnetfilter_queue)
add_executable(palpate_netem network/palpate_netem.cpp)
target_link_libraries(palpate_netem PRIVATE PkgConfig::NETFILTER_QUEUE)
install(TARGETS palpate_netem RUNTIME DESTINATION lib/palpate)
add_test(NAME network.hosts
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/network/test_hosts.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate> $<TARGET_FILE:palpate_monitor>
                 $<TARGET_FILE:palpate_netem> ${PROJECT_SOURCE_DIR}/tests/checkers)
set_tests_properties(network.hosts PROPERTIES TIMEOUT 420 RUN_SERIAL TRUE)

# Faults (issue 11): one trial per case of tools/fault_trials.py's campaign (domains 180-189),
# and a short soak (tools/soak.py, domain 190). Serial: they measure fades and rates.
add_test(NAME faults.trials
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/faults/test_faults.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate_monitor>)
set_tests_properties(faults.trials PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE)
add_test(NAME faults.soak
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/faults/test_soak.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate_monitor>)
set_tests_properties(faults.soak PROPERTIES TIMEOUT 200 RUN_SERIAL TRUE)

# Hostile input over DDS (issue 11): a raw Cyclone writer sends malformed, oversized, empty,
# mis-stamped and 10x-rate samples on every topic the closed loop reads.
add_executable(hostile_publisher hostile/hostile_publisher.c)
target_link_libraries(hostile_publisher PRIVATE palpate_msgs_c m)
add_test(NAME hostile.input
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/hostile/test_hostile_input.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate_monitor> $<TARGET_FILE:hostile_publisher>)
set_tests_properties(hostile.input PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# DDS-Security (issue 14): the closed loop secured on Fast DDS against five outsiders on its
# domain (no identity, another CA, no permission, an expired certificate, forged permissions),
# bad key material, and the vendor pairs secured (domains 100-102). Serial: it measures rates.
add_test(NAME security.graph
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/security/test_security.py
                 $<TARGET_FILE:palpate_container> $<TARGET_FILE:palpate>)
set_tests_properties(security.graph PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# Fuzzing (issue 14): every decoder's libFuzzer target (fuzz/, clang + ASan + UBSan, its own
# build in build/fuzz) replays its regression inputs and fuzzes 5 s from the seeds. About
# 5.5 min on this machine including the first build.
add_test(NAME fuzz.short COMMAND ${PROJECT_SOURCE_DIR}/fuzz/run --time 5)
# Serial: its instrumented build takes both cores for minutes.
set_tests_properties(fuzz.short PROPERTIES TIMEOUT 1200 RUN_SERIAL TRUE PROCESSORS 2)
