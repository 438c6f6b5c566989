find_package(CLI11 REQUIRED)
add_executable(palpate palpate_cli.cpp)
target_link_libraries(palpate PRIVATE palpate_dds palpate_msgs palpate_base CLI11::CLI11)
target_link_libraries(palpate PRIVATE palpate_bag)
install(TARGETS palpate RUNTIME DESTINATION bin)

add_executable(palpate_monitor palpate_monitor.cpp monitor_record.cpp)
target_link_libraries(palpate_monitor PRIVATE palpate_framework palpate_mcap CLI11::CLI11)
install(TARGETS palpate_monitor RUNTIME DESTINATION bin)
