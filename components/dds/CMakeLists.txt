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
