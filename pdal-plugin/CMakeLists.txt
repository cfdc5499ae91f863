# The tunnelscan PDAL plugin: four filter stages, each its own
# libpdal_plugin_filter_<name>.so, thin C++ over the tunnelscan C ABI.
# Included by the top-level CMakeLists.txt when find_package(PDAL 2.8 CONFIG)
# succeeds; the stages land in ${CMAKE_BINARY_DIR}/pdal-plugins, the directory
# to put on PDAL_DRIVER_PATH.

set(TUNNELSCAN_PDAL_PLUGIN_DIR "${CMAKE_BINARY_DIR}/pdal-plugins")

foreach(stage IN ITEMS station section register ring)
  set(name "tunnel${stage}")
  string(SUBSTRING "${stage}" 0 1 first)
  string(TOUPPER "${first}" first)
  string(SUBSTRING "${stage}" 1 -1 rest)
  set(class "Tunnel${first}${rest}Filter")
  set(target "pdal_plugin_filter_${name}")
  add_library(${target} SHARED src/${class}.cpp)
  target_compile_features(${target} PRIVATE cxx_std_17)
  target_include_directories(${target} SYSTEM PRIVATE ${PDAL_INCLUDE_DIRS})
  target_include_directories(${target} PRIVATE src)
  target_link_directories(${target} PRIVATE ${PDAL_LIBRARY_DIRS})
  target_link_libraries(${target} PRIVATE ${PDAL_LIBRARIES} tunnelscan::tunnelscan)
  # Each stage carries its own copy of the Rust library: keep its symbols
  # private so the stages loaded in one process never interpose.
  target_link_options(${target} PRIVATE "LINKER:--exclude-libs,ALL")
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  set_target_properties(${target} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY "${TUNNELSCAN_PDAL_PLUGIN_DIR}"
    CXX_VISIBILITY_PRESET hidden)
  install(TARGETS ${target} LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")
endforeach()

if(TUNNELSCAN_BUILD_TESTS)
  add_subdirectory(tests)
endif()
