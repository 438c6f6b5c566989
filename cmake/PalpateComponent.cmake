# palpate_add_component(NAME SOURCES... [LIBS ...])
# Builds one component as a shared library (libpalpate_component_NAME.so). Its
# PALPATE_REGISTER_COMPONENT line registers it when the library loads; palpate_container
# links every component library, so each runs alone or composed, by name.
function(palpate_add_component name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  set(target palpate_component_${name})
  add_library(${target} SHARED ${ARG_SOURCES})
  target_link_libraries(${target} PUBLIC palpate_framework palpate_msgs ${ARG_LIBS})
  # Components find config/ and friends in the source tree by default (parameters override).
  target_compile_definitions(${target} PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  set_property(GLOBAL APPEND PROPERTY PALPATE_COMPONENT_LIBS ${target})
endfunction()
