# palpate: haptic feedback for teleoperated surgical robots, as a graph of DDS components.
# One CMake project for the whole tree; colcon builds it as the single package `palpate`.
cmake_minimum_required(VERSION 3.22)
# C is enabled because PCL's VTK/MPI targets need it at generate time.
project(palpate VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_package(Eigen3 REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)

include(GNUInstallDirs)
# Installed programs find palpate's libraries without LD_LIBRARY_PATH.
set(CMAKE_INSTALL_RPATH "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}")
enable_testing()
include(cmake/PalpateIdl.cmake)
include(cmake/PalpateComponent.cmake)

# Where a built tree finds config/, bringup/ and scene_meshes/ (tests and tools).
set(PALPATE_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(idl)
add_subdirectory(components)
add_subdirectory(tests)

install(DIRECTORY config bringup scene_meshes DESTINATION share/palpate USE_SOURCE_PERMISSIONS)
