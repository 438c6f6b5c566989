# palpate_mcap: MCAP writer/reader and rosbag2 metadata, no DDS (compression from Debian's
# libzstd and liblz4). palpate_bag: the DDS-facing recorder, player and `palpate bag`.
find_package(PkgConfig REQUIRED)
find_package(nlohmann_json REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

palpate_add_core_library(palpate_mcap
  SOURCES src/crc32.cpp src/mcap_records.cpp src/compression.cpp src/mcap_writer.cpp
          src/mcap_reader.cpp src/bag_metadata.cpp
  PRIVATE_LIBS PkgConfig::ZSTD PkgConfig::LZ4 yaml-cpp)

add_library(palpate_bag SHARED src/recorder.cpp src/player.cpp src/bag_info.cpp src/bag_command.cpp)
target_include_directories(palpate_bag PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
find_package(CLI11 REQUIRED)
target_link_libraries(palpate_bag PUBLIC palpate_mcap palpate_dds palpate_msgs palpate_base CLI11::CLI11
                                  PRIVATE palpate_framework)
install(TARGETS palpate_bag LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

palpate_add_unit_test(bag.unit test_bag_mcap
  SOURCES test/test_mcap.cpp test/checker.cpp
  LIBS palpate_mcap palpate_msgs nlohmann_json::nlohmann_json
  TIMEOUT 120)
target_compile_definitions(test_bag_mcap PRIVATE PALPATE_CHECKERS_DIR="${CMAKE_SOURCE_DIR}/tests/checkers")

palpate_add_unit_test(bag.record test_bag_record
  SOURCES test/test_record_play.cpp test/checker.cpp
  LIBS palpate_bag nlohmann_json::nlohmann_json
  TIMEOUT 300)
target_compile_definitions(test_bag_record PRIVATE PALPATE_CHECKERS_DIR="${CMAKE_SOURCE_DIR}/tests/checkers")
