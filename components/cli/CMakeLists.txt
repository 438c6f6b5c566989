find_package(CLI11 REQUIRED)
add_executable(palpate palpate_cli.cpp)
target_link_libraries(palpate PRIVATE palpate_dds palpate_msgs palpate_base CLI11::CLI11 yaml-cpp)
target_link_libraries(palpate PRIVATE palpate_bag palpate_security_command)
install(TARGETS palpate RUNTIME DESTINATION bin)

# The monitor's run record (no DDS in it: fed from DDS or from a recording).
add_library(palpate_monitor_record STATIC monitor_record.cpp hop_trace.cpp)
target_link_libraries(palpate_monitor_record PUBLIC palpate_framework)
target_include_directories(palpate_monitor_record PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
palpate_add_unit_test(cli.monitor_record test_monitor_record SOURCES test/test_monitor_record.cpp test/test_hop_trace.cpp
  LIBS palpate_monitor_record)

add_executable(palpate_monitor palpate_monitor.cpp)
target_link_libraries(palpate_monitor PRIVATE palpate_monitor_record palpate_mcap CLI11::CLI11)
install(TARGETS palpate_monitor RUNTIME DESTINATION bin)

add_executable(palpate_hop_trace palpate_hop_trace.cpp)
target_link_libraries(palpate_hop_trace PRIVATE palpate_monitor_record palpate_dds palpate_msgs palpate_base CLI11::CLI11)
install(TARGETS palpate_hop_trace RUNTIME DESTINATION bin)
