# palpate_idl_generate(TARGET_PREFIX IDL_ROOT FILES...)
# Runs both generators on the same IDL files at build time:
#   fastddsgen → C++ types (the one serializer) in ${CMAKE_BINARY_DIR}/idl_gen/fastdds
#   idlc       → C types for raw-Cyclone test peers  in ${CMAKE_BINARY_DIR}/idl_gen/cyclone
#   tools/idl_codegen.py → palpate/msgs.hpp: names, printers, fillers, registry
# Each step is checked by cmake/check_outputs.cmake, so a generator that "succeeds" without
# writing its files fails the build.
find_program(FASTDDSGEN fastddsgen REQUIRED)
find_program(IDLC idlc REQUIRED)

function(palpate_idl_generate idl_root)
  set(files ${ARGN})
  set(fast_dir ${CMAKE_BINARY_DIR}/idl_gen/fastdds)
  set(cyc_dir ${CMAKE_BINARY_DIR}/idl_gen/cyclone)
  set(reg_dir ${CMAKE_BINARY_DIR}/idl_gen/registry)
  set(fast_sources)
  set(cyc_sources)
  set(abs_files)
  # Group files by package so fastddsgen starts once per package (it is a JVM).
  set(packages)
  foreach(f ${files})
    file(RELATIVE_PATH rel ${idl_root} ${f})
    get_filename_component(dir ${rel} DIRECTORY)
    list(APPEND packages ${dir})
    list(APPEND abs_files ${f})
  endforeach()
  list(REMOVE_DUPLICATES packages)
  foreach(pkg ${packages})
    set(pkg_files)
    set(pkg_outputs)
    foreach(f ${files})
      file(RELATIVE_PATH rel ${idl_root} ${f})
      get_filename_component(dir ${rel} DIRECTORY)
      if(dir STREQUAL pkg)
        get_filename_component(name ${f} NAME_WE)
        list(APPEND pkg_files ${f})
        list(APPEND pkg_outputs ${fast_dir}/${pkg}/${name}.h ${fast_dir}/${pkg}/${name}.cxx
                                ${fast_dir}/${pkg}/${name}PubSubTypes.h ${fast_dir}/${pkg}/${name}PubSubTypes.cxx)
        list(APPEND fast_sources ${fast_dir}/${pkg}/${name}.cxx)
        list(APPEND cyc_sources ${cyc_dir}/${pkg}/${name}.c)
        add_custom_command(
          OUTPUT ${cyc_dir}/${pkg}/${name}.c ${cyc_dir}/${pkg}/${name}.h
          COMMAND ${CMAKE_COMMAND} -E make_directory ${cyc_dir}/${pkg}
          COMMAND ${IDLC} -I ${idl_root} -o ${cyc_dir}/${pkg} ${f}
          COMMAND ${CMAKE_COMMAND} "-DOUTPUTS=${cyc_dir}/${pkg}/${name}.c;${cyc_dir}/${pkg}/${name}.h"
                  -DSTAMP=${f} -P ${PROJECT_SOURCE_DIR}/cmake/check_outputs.cmake
          DEPENDS ${f} ${PROJECT_SOURCE_DIR}/cmake/check_outputs.cmake
          COMMENT "idlc ${rel}" VERBATIM)
      endif()
    endforeach()
    add_custom_command(
      OUTPUT ${pkg_outputs}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${fast_dir}/${pkg}
      COMMAND ${FASTDDSGEN} -replace -I ${idl_root} -d ${fast_dir}/${pkg} ${pkg_files}
      COMMAND ${CMAKE_COMMAND} "-DOUTPUTS=${pkg_outputs}"
              -P ${PROJECT_SOURCE_DIR}/cmake/check_outputs.cmake
      DEPENDS ${pkg_files} ${PROJECT_SOURCE_DIR}/cmake/check_outputs.cmake
      COMMENT "fastddsgen ${pkg}" VERBATIM)
  endforeach()
  add_custom_command(
    OUTPUT ${reg_dir}/palpate/msgs.hpp ${reg_dir}/palpate_msgs_registry.cpp
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/idl_codegen.py ${reg_dir} ${idl_root} ${abs_files}
    DEPENDS ${abs_files} ${PROJECT_SOURCE_DIR}/tools/idl_codegen.py
    COMMENT "idl_codegen: palpate/msgs.hpp" VERBATIM)
  set(PALPATE_IDL_FAST_SOURCES ${fast_sources} PARENT_SCOPE)
  set(PALPATE_IDL_CYCLONE_SOURCES ${cyc_sources} PARENT_SCOPE)
  set(PALPATE_IDL_REGISTRY_SOURCES ${reg_dir}/palpate_msgs_registry.cpp PARENT_SCOPE)
  set(PALPATE_IDL_FAST_INCLUDE ${fast_dir} PARENT_SCOPE)
  set(PALPATE_IDL_CYCLONE_INCLUDE ${cyc_dir} PARENT_SCOPE)
  set(PALPATE_IDL_REGISTRY_INCLUDE ${reg_dir} PARENT_SCOPE)
endfunction()
