# palpate_dds: the typed two-vendor middleware layer.
add_library(palpate_dds SHARED
  src/participant.cpp
  src/qos.cpp
  src/fastdds_backend.cpp
  src/fastdds_receive_guard.cpp
  src/fastdds_qos.cpp
  src/cyclone_backend.cpp
  src/cyclone_sertype.cpp)
target_include_directories(palpate_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(palpate_dds PUBLIC fastcdr Threads::Threads palpate_security
                                  PRIVATE fastrtps CycloneDDS::ddsc yaml-cpp)
install(TARGETS palpate_dds LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(test_dds test/test_qos.cpp test/test_wire.cpp test/test_pubsub.cpp test/test_schemas.cpp test/test_sample_yaml.cpp)
target_link_libraries(test_dds PRIVATE palpate_dds palpate_msgs palpate_base GTest::gtest_main)
add_test(NAME dds.unit COMMAND test_dds)
set_tests_properties(dds.unit PROPERTIES TIMEOUT 120)

# Latency benchmark: palpate's layer vs the raw vendor APIs, measured in the same run.
set(joint_state_pubsub ${CMAKE_BINARY_DIR}/idl_gen/fastdds/sensor_msgs/msg/JointStatePubSubTypes.cxx)
set_source_files_properties(${joint_state_pubsub} PROPERTIES GENERATED TRUE)
# The raw-Cyclone side is C in its own library: idlc's and fastddsgen's headers share names.
add_library(palpate_bench_raw_cyclone STATIC bench/raw_cyclone.c)
target_link_libraries(palpate_bench_raw_cyclone PRIVATE palpate_msgs_c)
add_executable(palpate_latency_bench bench/latency_bench.cpp ${joint_state_pubsub})
add_dependencies(palpate_latency_bench palpate_msgs)
find_package(CLI11 REQUIRED)
target_link_libraries(palpate_latency_bench PRIVATE palpate_dds palpate_msgs palpate_bench_raw_cyclone fastrtps palpate_base CLI11::CLI11)
install(TARGETS palpate_latency_bench RUNTIME DESTINATION lib/palpate)
# The loop's five hops on raw Cyclone DDS, the anchor beside palpate_hop_trace (issue 12).
add_executable(palpate_raw_chain bench/raw_chain.c)
target_link_libraries(palpate_raw_chain PRIVATE palpate_bench_raw_cyclone palpate_msgs_c Threads::Threads)
install(TARGETS palpate_raw_chain RUNTIME DESTINATION lib/palpate)
# Smoke: exit 1 unless at least half the loops of the span came back.
add_test(NAME dds.raw_chain_smoke COMMAND palpate_raw_chain --duration 2 --domain 231)
set_tests_properties(dds.raw_chain_smoke PROPERTIES TIMEOUT 60)
# A smoke run (few samples, no timing assertion): the benchmark runs end to end on both vendors.
add_test(NAME dds.latency_bench_smoke COMMAND palpate_latency_bench --samples 100 --domain 91)
set_tests_properties(dds.latency_bench_smoke PROPERTIES TIMEOUT 300)
