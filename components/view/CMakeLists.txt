# palpate_view_server: the live view's server core, a Foxglove WebSocket protocol v1 server
# with static HTTP files on the same port (websocketpp 0.8.2 over standalone asio, both
# header-only from Debian). No DDS: palpate_view feeds it.
find_package(nlohmann_json REQUIRED)
palpate_add_core_library(palpate_view_server
  SOURCES src/foxglove_server.cpp src/client_sessions.cpp src/fanout.cpp src/foxglove_protocol.cpp src/http_files.cpp
  PRIVATE_LIBS nlohmann_json::nlohmann_json Threads::Threads)

palpate_add_unit_test(view.unit test_view_server
  SOURCES test/test_foxglove_protocol.cpp test/test_http_files.cpp test/test_fanout.cpp test/test_foxglove_server.cpp
  LIBS palpate_view_server nlohmann_json::nlohmann_json Threads::Threads COUNT_ALLOCATIONS TIMEOUT 60)
target_compile_definitions(test_view_server PRIVATE PALPATE_VIEW_THREE_DIR="/usr/share/javascript/three")
# test_fanout.cpp checks the publisher side (src/fanout.hpp) on its own.
target_include_directories(test_view_server PRIVATE src)

# A server on an ephemeral port with test channels, driven by an independent client
# (Foxglove's @foxglove/ws-protocol with ws, tests/checkers).
add_executable(palpate_view_server_fixture test/view_server_fixture.cpp)
target_link_libraries(palpate_view_server_fixture PRIVATE palpate_view_server nlohmann_json::nlohmann_json Threads::Threads)
find_program(NODE_EXECUTABLE node)
add_test(NAME view.server
         COMMAND ${NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/checkers/foxglove_ws_check.mjs
                 $<TARGET_FILE:palpate_view_server_fixture>)
set_tests_properties(view.server PROPERTIES TIMEOUT 120)
include(${CMAKE_CURRENT_SOURCE_DIR}/view.cmake)
