add_executable(palpate palpate_cli.cpp)
target_link_libraries(palpate PRIVATE palpate_dds palpate_msgs)
install(TARGETS palpate RUNTIME DESTINATION bin)
