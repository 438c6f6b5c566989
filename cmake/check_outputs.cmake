# Fails (so the build fails) unless every file in OUTPUTS exists and is not older than STAMP.
foreach(out ${OUTPUTS})
  if(NOT EXISTS "${out}")
    message(FATAL_ERROR "code generator did not write ${out}")
  endif()
  if(DEFINED STAMP AND "${STAMP}" IS_NEWER_THAN "${out}")
    message(FATAL_ERROR "code generator left ${out} older than ${STAMP}")
  endif()
endforeach()
