find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
get_property(component_libs GLOBAL PROPERTY PALPATE_COMPONENT_LIBS)
add_executable(palpate_container container_main.cpp process_spec.cpp describe.cpp)
# --no-as-needed keeps every component library loaded, so their registrations run.
target_link_libraries(palpate_container PRIVATE palpate_framework CLI11::CLI11 nlohmann_json::nlohmann_json
  -Wl,--no-as-needed ${component_libs} -Wl,--as-needed)
install(TARGETS palpate_container RUNTIME DESTINATION lib/palpate)
set_property(GLOBAL PROPERTY PALPATE_CONTAINER_TARGET palpate_container)

palpate_add_unit_test(container.unit test_container SOURCES test/test_process_spec.cpp process_spec.cpp LIBS palpate_framework)
target_include_directories(test_container PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
