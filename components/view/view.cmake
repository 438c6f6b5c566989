# The live view's own part (included by this folder's CMakeLists.txt): the model that turns
# the loop's topics into markers, /tf and page JSON (no DDS), and the palpate::View component
# (the DDS side: inputs, view topics, the topic bridge), plus the browser page as data.
palpate_add_core_library(palpate_view_model SOURCES src/view_model.cpp
  PUBLIC_LIBS palpate_msgs Eigen3::Eigen)
# pose_msgs.hpp / stamp.hpp: header-only msg ↔ Eigen helpers of the framework (no DDS in them).
target_include_directories(palpate_view_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/components/framework/include>)
palpate_add_unit_test(view.model test_view_model SOURCES test/test_view_model.cpp LIBS palpate_view_model)

palpate_add_component(view SOURCES view_component.cpp src/topic_bridge.cpp
  LIBS palpate_view_model palpate_view_server)

# The page: installed as share/palpate/view; the build tree links it (see the root CMakeLists).
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/page ${PALPATE_BUILD_DATA_DIR}/view SYMBOLIC)
install(DIRECTORY page/ DESTINATION share/palpate/view)
