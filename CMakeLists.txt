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
# Installed programs find palpate's libraries relative to themselves (lib/, lib/palpate/,
# bin/), so a copied install runs on its own libraries and data.
set(CMAKE_INSTALL_RPATH "\$ORIGIN:\$ORIGIN/..:\$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
enable_testing()
include(cmake/PalpateIdl.cmake)
include(cmake/PalpateComponent.cmake)

# The build tree has the install's layout for data: lib/libpalpate_base.so finds
# share/palpate/ beside it (components/base). Here share/palpate/ links to the checkout's
# data; the install copies it, so installed binaries never read the checkout.
set(PALPATE_BUILD_DATA_DIR ${PROJECT_BINARY_DIR}/share/palpate)
file(MAKE_DIRECTORY ${PALPATE_BUILD_DATA_DIR})
foreach(dir config bringup scene_meshes tools)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${dir} ${PALPATE_BUILD_DATA_DIR}/${dir} SYMBOLIC)
endforeach()

add_subdirectory(idl)
add_subdirectory(components)
add_subdirectory(tests)

install(DIRECTORY config bringup scene_meshes tools DESTINATION share/palpate USE_SOURCE_PERMISSIONS
        PATTERN __pycache__ EXCLUDE)
