# End-to-end tests of the PDAL stages: the real `pdal` application on
# pipelines, checked against the tunnelscan CLI, closed forms and PDAL's own
# filters.transformation (test_stages.py), and the bad-input table
# (test_bad_input.py).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
find_program(PDAL_APP pdal HINTS "${PDAL_LIBRARY_DIRS}/../bin" REQUIRED)

add_test(NAME pdal_stages
  COMMAND "${CMAKE_COMMAND}" -E env
          "PDAL=${PDAL_APP}"
          "PDAL_DRIVER_PATH=${TUNNELSCAN_PDAL_PLUGIN_DIR}"
          "TUNNELSCAN=${TUNNELSCAN_CLI}"
          "SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data"
          "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/test_stages.py")
set_tests_properties(pdal_stages PROPERTIES TIMEOUT 900)

# The bad-input table of the stages (test_bad_input.py): bad options, missing
# and garbage files, clashing dimensions, NaN and empty clouds; PDAL errors
# naming the input, no crash of pdal.
add_test(NAME pdal_bad_input
  COMMAND "${CMAKE_COMMAND}" -E env
          "PDAL=${PDAL_APP}"
          "PDAL_DRIVER_PATH=${TUNNELSCAN_PDAL_PLUGIN_DIR}"
          "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/test_bad_input.py")
set_tests_properties(pdal_bad_input PROPERTIES TIMEOUT 900)
