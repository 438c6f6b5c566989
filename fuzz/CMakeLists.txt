# palpate's fuzz targets (docs/fuzzing.md): libFuzzer + AddressSanitizer + UndefinedBehaviorSanitizer,
# clang only. A project of its own, apart from the colcon build: it compiles just the palpate
# sources each decoder needs, instrumented, and generates the IDL code itself (fastddsgen), so it
# does not depend on the main build having run. `fuzz/run` configures and builds it in
# build/fuzz:
#
#   cmake -S fuzz -B build/fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++
#   cmake --build build/fuzz -j2
cmake_minimum_required(VERSION 3.22)
project(palpate_fuzz LANGUAGES C CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Fuzz)
endif()
get_filename_component(PALPATE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
set(C ${PALPATE_ROOT}/components)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_package(fastcdr REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(fcl REQUIRED)
find_package(assimp REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common filters features search kdtree surface io)
find_package(nlohmann_json REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(tinyxml2 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

# Every palpate source here is instrumented for coverage and checked by both sanitizers; an
# undefined behaviour aborts (a finding), it is not only printed. -O1 keeps ASan's reports exact
# and the build short; the system libraries (yaml-cpp, Fast CDR, PCL, FCL, OpenSSL, ...) are
# Debian's, not instrumented.
set(FUZZ_COMPILE_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                       -fno-omit-frame-pointer -g -O1)
set(FUZZ_LINK_FLAGS -fsanitize=fuzzer,address,undefined)
add_compile_options(-Wall -Wno-unused-parameter)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# The IDL types, generated here by palpate's own rules (cmake/PalpateIdl.cmake), which take the
# checkout from PROJECT_SOURCE_DIR: set it to the checkout for that call only.
function(fuzz_idl_generate)
  set(PROJECT_SOURCE_DIR ${PALPATE_ROOT})
  include(${PALPATE_ROOT}/cmake/PalpateIdl.cmake)
  file(GLOB_RECURSE idl_files CONFIGURE_DEPENDS ${PALPATE_ROOT}/idl/*.idl)
  list(SORT idl_files)
  palpate_idl_generate(${PALPATE_ROOT}/idl ${idl_files})
  foreach(v PALPATE_IDL_FAST_SOURCES PALPATE_IDL_REGISTRY_SOURCES PALPATE_IDL_FAST_INCLUDE PALPATE_IDL_REGISTRY_INCLUDE)
    set(${v} ${${v}} PARENT_SCOPE)
  endforeach()
endfunction()
fuzz_idl_generate()

# One static library per piece of palpate the targets use, compiled from the component's own
# sources and include directories. The lists are subsets of the components' own (only the
# decoders and what they call: no Embree, no DDS participant, no component), so they cannot be
# the same variable; a source a decoder starts to need is added here too. ctest fuzz.short
# builds this project in every ./tests/run, so a list out of step fails there (an undefined
# symbol at link time), not silently.
function(fuzz_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;INCLUDES;LIBS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${FUZZ_COMPILE_FLAGS})
  target_include_directories(${name} PUBLIC ${ARG_INCLUDES})
  target_link_libraries(${name} PUBLIC ${ARG_LIBS})
endfunction()

fuzz_library(fz_msgs SOURCES ${PALPATE_IDL_FAST_SOURCES} ${PALPATE_IDL_REGISTRY_SOURCES}
  INCLUDES ${PALPATE_IDL_FAST_INCLUDE} ${PALPATE_IDL_REGISTRY_INCLUDE} ${C}/dds/include
  LIBS fastcdr yaml-cpp)
target_compile_options(fz_msgs PRIVATE -Wno-all)
fuzz_library(fz_base SOURCES ${C}/base/src/data_path.cpp INCLUDES ${C}/base/include LIBS ${CMAKE_DL_LIBS})
fuzz_library(fz_geometry SOURCES ${C}/geometry/src/triangle_mesh.cpp ${C}/geometry/src/scene_io.cpp
                                 ${C}/geometry/src/mesh_loader.cpp
  INCLUDES ${C}/geometry/include LIBS Eigen3::Eigen yaml-cpp ${CMAKE_DL_LIBS})
fuzz_library(fz_collision
  SOURCES ${C}/collision/src/scene_model.cpp ${C}/collision/src/obb_fitter.cpp ${C}/collision/src/query_data.cpp
          ${C}/collision/src/spr_query.cpp ${C}/collision/src/proxy_strategy.cpp
          ${C}/collision/src/paper_strategies.cpp ${C}/collision/src/live_scene.cpp ${C}/collision/src/shaft_query.cpp
  INCLUDES ${C}/collision/include LIBS fz_geometry fcl)
fuzz_library(fz_perception SOURCES ${C}/perception/src/point_cloud.cpp
  INCLUDES ${C}/perception/include LIBS fz_geometry ${PCL_LIBRARIES})
target_include_directories(fz_perception SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
fuzz_library(fz_sensors SOURCES ${C}/sensors/src/cloud_files.cpp ${C}/sensors/src/pcd_reader.cpp INCLUDES ${C}/sensors/include LIBS fz_perception)
fuzz_library(fz_view SOURCES ${C}/view/src/foxglove_protocol.cpp ${C}/view/src/http_files.cpp
  INCLUDES ${C}/view/include LIBS nlohmann_json::nlohmann_json)
fuzz_library(fz_mcap
  SOURCES ${C}/bag/src/crc32.cpp ${C}/bag/src/mcap_records.cpp ${C}/bag/src/compression.cpp
          ${C}/bag/src/mcap_writer.cpp ${C}/bag/src/mcap_reader.cpp ${C}/bag/src/bag_metadata.cpp
  INCLUDES ${C}/bag/include LIBS PkgConfig::ZSTD PkgConfig::LZ4 yaml-cpp)
fuzz_library(fz_qos SOURCES ${C}/dds/src/qos.cpp INCLUDES ${C}/dds/include LIBS yaml-cpp)
fuzz_library(fz_parameters SOURCES ${C}/framework/src/parameters.cpp
  INCLUDES ${C}/framework/include LIBS fz_base yaml-cpp Eigen3::Eigen)
fuzz_library(fz_security SOURCES ${C}/security/src/keystore.cpp
  INCLUDES ${C}/security/include LIBS OpenSSL::Crypto tinyxml2::tinyxml2)
# The container's reader of the launcher's specs; its header reaches the component and DDS
# headers (declarations only: nothing of them is linked).
fuzz_library(fz_process_spec SOURCES ${C}/container/process_spec.cpp
  INCLUDES ${C}/container ${C}/framework/include ${C}/dds/include ${C}/security/include
  LIBS fz_base fastcdr yaml-cpp Eigen3::Eigen)

# The child process load_mesh_file runs assimp in (lib/palpate/ beside the library, which here is
# the target's own executable: bin/palpate/palpate_mesh_loader). It runs under RLIMIT_AS, which
# AddressSanitizer's shadow memory cannot; it is built with UndefinedBehaviorSanitizer only, whose
# report (to a log file, not the error text the input can steer) the mesh targets treat as a
# finding (targets/fuzz_support.hpp).
add_executable(palpate_mesh_loader ${C}/geometry/src/mesh_loader_main.cpp)
target_compile_options(palpate_mesh_loader PRIVATE -fsanitize=undefined -fno-sanitize-recover=undefined -g -O1)
target_link_options(palpate_mesh_loader PRIVATE -fsanitize=undefined)
target_link_libraries(palpate_mesh_loader PRIVATE assimp::assimp)
set_target_properties(palpate_mesh_loader PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin/palpate)

# fuzz_target(NAME LIBS...): targets/NAME.cpp → bin/fuzz_NAME
set(FUZZ_TARGETS)
function(fuzz_target name)
  add_executable(fuzz_${name} targets/${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE ${FUZZ_COMPILE_FLAGS})
  target_link_options(fuzz_${name} PRIVATE ${FUZZ_LINK_FLAGS})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/targets)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  set(FUZZ_TARGETS ${FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

fuzz_target(cdr fz_msgs)
fuzz_target(point_cloud fz_perception fz_msgs)
fuzz_target(scene_mesh fz_collision fz_msgs)
target_include_directories(fuzz_scene_mesh PRIVATE ${C}/framework/include)
fuzz_target(cloud_file fz_sensors)
fuzz_target(scene_file fz_geometry)
fuzz_target(mesh_file fz_geometry)
add_dependencies(fuzz_scene_file palpate_mesh_loader)
add_dependencies(fuzz_mesh_file palpate_mesh_loader)
fuzz_target(qos_file fz_qos)
fuzz_target(parameters fz_parameters)
fuzz_target(process_spec fz_process_spec)
fuzz_target(mcap fz_mcap)
fuzz_target(compression fz_mcap)
fuzz_target(bag_metadata fz_mcap)
fuzz_target(keystore fz_security)
fuzz_target(view_requests fz_view)

# The seed maker (not a fuzz target): writes seeds made by palpate's own writers — a sample of
# every IDL type, clouds, scene meshes, MCAP recordings, an enclave, cloud files — into a
# directory. Its palpate libraries carry the fuzzer's coverage instrumentation, hence
# fuzzer-no-link at its link too.
add_executable(fuzz_make_seeds seeds/make_seeds.cpp)
target_compile_options(fuzz_make_seeds PRIVATE -fsanitize=address,undefined -g -O1)
target_link_options(fuzz_make_seeds PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
target_include_directories(fuzz_make_seeds PRIVATE ${C}/framework/include ${CMAKE_CURRENT_SOURCE_DIR}/targets)
target_link_libraries(fuzz_make_seeds PRIVATE fz_msgs fz_mcap fz_security fz_sensors)

file(WRITE ${PROJECT_BINARY_DIR}/targets.txt "")
foreach(t ${FUZZ_TARGETS})
  file(APPEND ${PROJECT_BINARY_DIR}/targets.txt "${t}\n")
endforeach()
