# ctest install_consumer: installs the build into a scratch prefix, then builds
# and runs (1) a CMake project using find_package(tunnelscan) and (2) a C
# program compiled with `pkg-config --cflags --libs tunnelscan`.
# Arguments: BUILD_DIR WORK_DIR CONSUMER_DIR GENERATOR CXX CC.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()

set(prefix "${WORK_DIR}/prefix")
file(REMOVE_RECURSE "${WORK_DIR}")
run("${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${prefix}")

run("${CMAKE_COMMAND}" -S "${CONSUMER_DIR}" -B "${WORK_DIR}/build" -G "${GENERATOR}"
    "-DCMAKE_PREFIX_PATH=${prefix}" "-DCMAKE_CXX_COMPILER=${CXX}")
run("${CMAKE_COMMAND}" --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/consumer")

find_program(PKG_CONFIG pkg-config)
if(PKG_CONFIG)
  file(GLOB pcdirs "${prefix}/lib*/pkgconfig")
  set(ENV{PKG_CONFIG_PATH} "${pcdirs}")
  execute_process(COMMAND "${PKG_CONFIG}" --cflags --libs --static tunnelscan
    RESULT_VARIABLE rc OUTPUT_VARIABLE flags OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "pkg-config does not find tunnelscan.pc under ${prefix}")
  endif()
  separate_arguments(flags UNIX_COMMAND "${flags}")
  run("${CC}" -std=c11 -Wall -Werror "${CONSUMER_DIR}/main.c" -o "${WORK_DIR}/consumer_c" ${flags})
  run("${WORK_DIR}/consumer_c")
else()
  message(STATUS "pkg-config not found: the pkg-config consumer is skipped")
endif()
