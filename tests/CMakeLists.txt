# C and C++ tests of the C ABI, run by ctest:
#   c_abi, cpp_abi                 every export, closed forms and error paths
#   c_abi_asan, cpp_abi_asan       the same under AddressSanitizer (leaks included)
#   c_abi_valgrind, cpp_abi_valgrind, c_rings_valgrind  under valgrind memcheck (when installed)
#   c_bad_input, c_bad_input_asan  the bad-input table (NULL, NaN, empty, absurd sizes, bad files)
#   c_scan_file, c_scan_file_asan  sections cut from LAS and COPC files against the in-memory routing
#   c_rings, c_rings_asan          ring fits and Ring/Segment labels against planted ellipses, the
#                                  `tunnelscan rings` JSON, and the issue's bad inputs
#   c_axis, c_axis_asan            the as-built axis of a planted off-design circle (and its bad inputs)
#   c_run, c_run_asan              tunnelscan_run_project on the demo project against `tunnelscan run`
#                                  (summary.json, headline and every table identical), progress, bad input
#   install_consumer               cmake --install, then find_package(tunnelscan) and pkg-config consumers
#   pcl_svd_agreement              tunnelscan_register vs PCL TransformationEstimationSVD (PCL)
#   pcl_section_filter             tunnelscan::pcl::SectionFilter on a synthetic cloud (PCL)
#   section_filter_example         the example program's closed-form output (PCL)
# and the benchmark program pcl_svd_benchmark (not a test).

set(TUNNELSCAN_TEST_SCRATCH "${CMAKE_CURRENT_BINARY_DIR}/scratch")
file(MAKE_DIRECTORY "${TUNNELSCAN_TEST_SCRATCH}")
set(TUNNELSCAN_ASAN_FLAGS -fsanitize=address -fno-omit-frame-pointer)

function(tunnelscan_abi_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tunnelscan::tunnelscan)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/c")
  if(source MATCHES "\\.c$")
    set_target_properties(${name} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  else()
    set_target_properties(${name} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  endif()
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  foreach(flag IN LISTS ARGN)
    target_compile_options(${name} PRIVATE ${flag})
    target_link_options(${name} PRIVATE ${flag})
  endforeach()
endfunction()

tunnelscan_abi_test(test_abi c/test_abi.c)
tunnelscan_abi_test(test_abi_asan c/test_abi.c ${TUNNELSCAN_ASAN_FLAGS})
tunnelscan_abi_test(test_abi_cpp cpp/test_abi.cpp)
tunnelscan_abi_test(test_abi_cpp_asan cpp/test_abi.cpp ${TUNNELSCAN_ASAN_FLAGS})

add_test(NAME c_abi COMMAND test_abi "${TUNNELSCAN_TEST_SCRATCH}")
add_test(NAME c_abi_asan COMMAND test_abi_asan "${TUNNELSCAN_TEST_SCRATCH}")
add_test(NAME cpp_abi COMMAND test_abi_cpp "${TUNNELSCAN_TEST_SCRATCH}")
add_test(NAME cpp_abi_asan COMMAND test_abi_cpp_asan "${TUNNELSCAN_TEST_SCRATCH}")
tunnelscan_abi_test(test_bad_input c/test_bad_input.c)
tunnelscan_abi_test(test_bad_input_asan c/test_bad_input.c ${TUNNELSCAN_ASAN_FLAGS})
add_test(NAME c_bad_input COMMAND test_bad_input "${TUNNELSCAN_TEST_SCRATCH}")
add_test(NAME c_bad_input_asan COMMAND test_bad_input_asan "${TUNNELSCAN_TEST_SCRATCH}")
tunnelscan_abi_test(test_scan_file c/test_scan_file.c)
tunnelscan_abi_test(test_scan_file_asan c/test_scan_file.c ${TUNNELSCAN_ASAN_FLAGS})
add_test(NAME c_scan_file COMMAND test_scan_file "${CMAKE_CURRENT_SOURCE_DIR}/data/copc")
add_test(NAME c_scan_file_asan COMMAND test_scan_file_asan "${CMAKE_CURRENT_SOURCE_DIR}/data/copc")
tunnelscan_abi_test(test_rings c/test_rings.c)
tunnelscan_abi_test(test_rings_asan c/test_rings.c ${TUNNELSCAN_ASAN_FLAGS})
add_test(NAME c_rings COMMAND test_rings "${TUNNELSCAN_TEST_SCRATCH}" "${TUNNELSCAN_CLI}")
add_test(NAME c_rings_asan COMMAND test_rings_asan "${TUNNELSCAN_TEST_SCRATCH}" "${TUNNELSCAN_CLI}")
tunnelscan_abi_test(test_axis c/test_axis.c)
tunnelscan_abi_test(test_axis_asan c/test_axis.c ${TUNNELSCAN_ASAN_FLAGS})
add_test(NAME c_axis COMMAND test_axis)
add_test(NAME c_axis_asan COMMAND test_axis_asan)

tunnelscan_abi_test(test_run c/test_run.c)
tunnelscan_abi_test(test_run_asan c/test_run.c ${TUNNELSCAN_ASAN_FLAGS})
add_test(NAME c_run COMMAND test_run "${TUNNELSCAN_TEST_SCRATCH}/run" "${TUNNELSCAN_CLI}")
add_test(NAME c_run_asan COMMAND test_run_asan "${TUNNELSCAN_TEST_SCRATCH}/run-asan" "${TUNNELSCAN_CLI}")
file(MAKE_DIRECTORY "${TUNNELSCAN_TEST_SCRATCH}/run" "${TUNNELSCAN_TEST_SCRATCH}/run-asan")
set_tests_properties(c_abi_asan cpp_abi_asan c_bad_input_asan c_scan_file_asan c_rings_asan c_axis_asan PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=0")

find_program(VALGRIND valgrind)
if(VALGRIND)
  add_test(NAME c_abi_valgrind
    COMMAND "${VALGRIND}" --quiet --leak-check=full --show-leak-kinds=definite,indirect
            --errors-for-leak-kinds=definite,indirect --error-exitcode=1
            $<TARGET_FILE:test_abi> "${TUNNELSCAN_TEST_SCRATCH}")
  add_test(NAME cpp_abi_valgrind
    COMMAND "${VALGRIND}" --quiet --leak-check=full --show-leak-kinds=definite,indirect
            --errors-for-leak-kinds=definite,indirect --error-exitcode=1
            $<TARGET_FILE:test_abi_cpp> "${TUNNELSCAN_TEST_SCRATCH}")
  add_test(NAME c_rings_valgrind
    COMMAND "${VALGRIND}" --quiet --leak-check=full --show-leak-kinds=definite,indirect
            --errors-for-leak-kinds=definite,indirect --error-exitcode=1
            $<TARGET_FILE:test_rings> "${TUNNELSCAN_TEST_SCRATCH}" "${TUNNELSCAN_CLI}")
else()
  if(TUNNELSCAN_REQUIRE_ALL)
    message(FATAL_ERROR "valgrind not found and TUNNELSCAN_TEST_DATA=required: run .ci/setup")
  endif()
  message(STATUS "valgrind not found: tests c_abi_valgrind, cpp_abi_valgrind, c_rings_valgrind skipped (the ASan tests still check leaks)")
endif()

add_test(NAME install_consumer
  COMMAND "${CMAKE_COMMAND}"
          -DBUILD_DIR=${CMAKE_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
          -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/cpp/consumer
          -DGENERATOR=${CMAKE_GENERATOR}
          -DCXX=${CMAKE_CXX_COMPILER}
          -DCC=${CMAKE_C_COMPILER}
          -P "${CMAKE_CURRENT_SOURCE_DIR}/cpp/consumer/run.cmake")

if(TUNNELSCAN_PCL_FOUND)
  add_executable(pcl_svd_agreement cpp/pcl_svd_agreement.cpp)
  target_link_libraries(pcl_svd_agreement PRIVATE tunnelscan::tunnelscan ${PCL_LIBRARIES})
  target_include_directories(pcl_svd_agreement SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  set_target_properties(pcl_svd_agreement PROPERTIES CXX_STANDARD 17)
  add_test(NAME pcl_svd_agreement
    COMMAND pcl_svd_agreement "${TUNNELSCAN_SHARED_DATA}/pcl/bun0.pcd" "${TUNNELSCAN_SHARED_DATA}/pcl/bun4.pcd")

  # Near-collinear pairs (σ2/σ1 ≈ 1e-3, pairs within centimetres of a 100 m
  # line): the case where a plain 3×3 SVD loses digits; registration polishes
  # its rotation by Newton steps on SO(3) to agree with PCL's Jacobi SVD.
  add_test(NAME pcl_svd_agreement_ill_conditioned COMMAND pcl_svd_agreement --ill-conditioned)

  add_executable(pcl_svd_benchmark cpp/pcl_svd_benchmark.cpp)
  target_link_libraries(pcl_svd_benchmark PRIVATE tunnelscan::tunnelscan ${PCL_LIBRARIES})
  target_include_directories(pcl_svd_benchmark SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  set_target_properties(pcl_svd_benchmark PROPERTIES CXX_STANDARD 17)

  add_executable(test_section_filter cpp/test_section_filter.cpp)
  target_link_libraries(test_section_filter PRIVATE tunnelscan::tunnelscan ${PCL_LIBRARIES})
  target_include_directories(test_section_filter SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  set_target_properties(test_section_filter PROPERTIES CXX_STANDARD 17)
  target_compile_options(test_section_filter PRIVATE -Wall -Wextra -Wpedantic -Werror)
  add_test(NAME pcl_section_filter COMMAND test_section_filter)

  # The example's synthetic scan: the slab at station 50 holds 5 rings of 61
  # points and sees the 5 cm bulge as the largest outward deviation.
  add_test(NAME section_filter_example COMMAND section_filter_example)
  set_tests_properties(section_filter_example PROPERTIES
    PASS_REGULAR_EXPRESSION "305 of 305061 points.*max outward \\+0\\.0500 m")
endif()
