get_property(component_libs GLOBAL PROPERTY PALPATE_COMPONENT_LIBS)
add_executable(palpate_container container_main.cpp)
target_compile_definitions(palpate_container PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# --no-as-needed keeps every component library loaded, so their registrations run.
target_link_libraries(palpate_container PRIVATE palpate_framework
  -Wl,--no-as-needed ${component_libs} -Wl,--as-needed)
install(TARGETS palpate_container RUNTIME DESTINATION lib/palpate)
set_property(GLOBAL PROPERTY PALPATE_CONTAINER_TARGET palpate_container)
