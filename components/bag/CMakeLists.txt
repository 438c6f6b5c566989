# palpate_mcap: MCAP writer/reader and rosbag2 metadata, no DDS (compression from Debian's
# libzstd and liblz4).
find_package(PkgConfig REQUIRED)
find_package(nlohmann_json REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

palpate_add_core_library(palpate_mcap
  SOURCES src/crc32.cpp src/mcap_records.cpp src/compression.cpp src/mcap_writer.cpp
          src/mcap_reader.cpp src/bag_metadata.cpp
  PRIVATE_LIBS PkgConfig::ZSTD PkgConfig::LZ4 yaml-cpp)

palpate_add_unit_test(bag.unit test_bag_mcap
  SOURCES test/test_mcap.cpp test/checker.cpp
  LIBS palpate_mcap palpate_msgs nlohmann_json::nlohmann_json
  TIMEOUT 120)
target_compile_definitions(test_bag_mcap PRIVATE PALPATE_CHECKERS_DIR="${CMAKE_SOURCE_DIR}/tests/checkers")

