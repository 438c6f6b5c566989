# palpate_base: the bottom layer (no dependencies): where installed data is found.
# Built into lib/ of the build tree so that the build tree has the install's layout:
# lib/libpalpate_base.so beside share/palpate/ (links to the checkout's data, see below).
palpate_add_core_library(palpate_base SOURCES src/data_path.cpp PRIVATE_LIBS ${CMAKE_DL_LIBS})
set_target_properties(palpate_base PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

palpate_add_unit_test(base.unit test_base SOURCES test/test_data_path.cpp LIBS palpate_base)
