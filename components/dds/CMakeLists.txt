# palpate_dds: the typed two-vendor middleware layer.
add_library(palpate_dds SHARED
  src/participant.cpp
  src/qos.cpp
  src/fastdds_backend.cpp
  src/cyclone_backend.cpp
  src/cyclone_sertype.cpp)
target_include_directories(palpate_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(palpate_dds PUBLIC fastcdr Threads::Threads
                                  PRIVATE fastrtps CycloneDDS::ddsc yaml-cpp)
install(TARGETS palpate_dds LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(test_dds test/test_qos.cpp test/test_wire.cpp test/test_pubsub.cpp)
target_compile_definitions(test_dds PRIVATE PALPATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_dds PRIVATE palpate_dds palpate_msgs GTest::gtest_main)
add_test(NAME dds.unit COMMAND test_dds)
set_tests_properties(dds.unit PROPERTIES TIMEOUT 120)
