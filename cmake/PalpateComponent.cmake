# palpate_add_component(NAME SOURCES... [LIBS ...])
# Builds one component as a shared library (libpalpate_component_NAME.so). Its
# PALPATE_REGISTER_COMPONENT line registers it when the library loads; palpate_container
# links every component library, so each runs alone or composed, by name.
function(palpate_add_component name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  set(target palpate_component_${name})
  add_library(${target} SHARED ${ARG_SOURCES})
  target_link_libraries(${target} PUBLIC palpate_framework palpate_msgs ${ARG_LIBS})
  install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  set_property(GLOBAL APPEND PROPERTY PALPATE_COMPONENT_LIBS ${target})
endfunction()

# palpate_add_core_library(NAME SOURCES... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# A component's core: a shared library with no DDS, its headers in include/.
function(palpate_add_core_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(${name} SHARED ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
  install(TARGETS ${name} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# palpate_add_unit_test(TEST_NAME EXECUTABLE SOURCES... LIBS ... [COUNT_ALLOCATIONS] [TIMEOUT s])
# A GoogleTest executable next to the code it tests. COUNT_ALLOCATIONS links the malloc
# counter (components/robot_model/test/alloc_counter.hpp) for "does not allocate" tests.
function(palpate_add_unit_test test_name exe)
  cmake_parse_arguments(ARG "COUNT_ALLOCATIONS" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${exe} ${ARG_SOURCES})
  target_link_libraries(${exe} PRIVATE ${ARG_LIBS} palpate_base GTest::gtest_main)
  if(ARG_COUNT_ALLOCATIONS)
    # As a whole archive, so its malloc interposes for the entire binary.
    target_link_libraries(${exe} PRIVATE -Wl,--whole-archive palpate_alloc_counter -Wl,--no-whole-archive)
  endif()
  add_test(NAME ${test_name} COMMAND ${exe})
  if(ARG_TIMEOUT)
    set_tests_properties(${test_name} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  endif()
endfunction()
