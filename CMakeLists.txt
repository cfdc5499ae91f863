# tunnelscan: CMake build of the Rust static library, its C/C++ tests, the
# PCL cross-checks and (when PDAL is installed) the PDAL plugin.
#
#   cmake -S . -B build && cmake --build build && ctest --test-dir build
#   cmake --install build --prefix /usr/local
#
# The library is built by cargo (no network beyond the crates registry); CMake
# wraps it as the imported target tunnelscan::tunnelscan.
cmake_minimum_required(VERSION 3.16)
project(tunnelscan VERSION 0.1.0 LANGUAGES C CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(TUNNELSCAN_BUILD_TESTS "Build the C/C++ tests and PCL cross-checks" ON)
option(TUNNELSCAN_WITH_PCL "Build the PCL cross-checks, benchmark and filter example when PCL is found" ON)
set(TUNNELSCAN_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
  "Real test data (pcl/bun0.pcd, bun4.pcd); tests that need it skip files that are absent")
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(TUNNELSCAN_BUILD_PDAL_PLUGIN "Build the PDAL plugin when PDAL is found" ON)
set(TUNNELSCAN_PDAL_PREFIX "/opt/pdal" CACHE PATH
  "Where to look for PDAL first (the prefix ../shared/third_party/build-pdal.sh installs into)")
# Under CI (TUNNELSCAN_TEST_DATA=required, set by .ci/test) nothing may be
# skipped: a missing PCL or PDAL fails the configure step instead.
if("$ENV{TUNNELSCAN_TEST_DATA}" STREQUAL "required")
  set(TUNNELSCAN_REQUIRE_ALL ON)
else()
  set(TUNNELSCAN_REQUIRE_ALL OFF)
endif()

find_package(Threads REQUIRED)
find_program(CARGO cargo REQUIRED)

set(TUNNELSCAN_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo" CACHE PATH "cargo target directory for the CMake build")
set(TUNNELSCAN_STATIC_LIB "${TUNNELSCAN_CARGO_TARGET_DIR}/release/${CMAKE_STATIC_LIBRARY_PREFIX}tunnelscan${CMAKE_STATIC_LIBRARY_SUFFIX}")
set(TUNNELSCAN_CLI "${TUNNELSCAN_CARGO_TARGET_DIR}/release/tunnelscan${CMAKE_EXECUTABLE_SUFFIX}")
file(GLOB_RECURSE TUNNELSCAN_RUST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.rs")

# The tests of the panic boundary link a second copy of the library built with
# the cargo feature `debug-panic` (it adds tunnelscan_debug_force_panic, which
# the installed library and header do not have). Both builds share the target
# directory, so only the crate itself is compiled twice; they run in one
# command, the test copy first, so that the library cargo leaves in release/
# (the one linked and installed) is always the plain build.
set(TUNNELSCAN_TEST_STATIC_LIB "${CMAKE_BINARY_DIR}/debug-panic/${CMAKE_STATIC_LIBRARY_PREFIX}tunnelscan${CMAKE_STATIC_LIBRARY_SUFFIX}")
set(TUNNELSCAN_CARGO_LIBS "${TUNNELSCAN_STATIC_LIB}")
set(TUNNELSCAN_TEST_LIB_COMMANDS)
if(TUNNELSCAN_BUILD_TESTS)
  list(APPEND TUNNELSCAN_CARGO_LIBS "${TUNNELSCAN_TEST_STATIC_LIB}")
  set(TUNNELSCAN_TEST_LIB_COMMANDS
    COMMAND "${CMAKE_COMMAND}" -E env "CARGO_TARGET_DIR=${TUNNELSCAN_CARGO_TARGET_DIR}"
            "${CARGO}" build --release --lib --locked --features debug-panic
    COMMAND "${CMAKE_COMMAND}" -E copy "${TUNNELSCAN_STATIC_LIB}" "${TUNNELSCAN_TEST_STATIC_LIB}")
endif()

add_custom_command(
  OUTPUT ${TUNNELSCAN_CARGO_LIBS} "${TUNNELSCAN_CLI}"
  ${TUNNELSCAN_TEST_LIB_COMMANDS}
  COMMAND "${CMAKE_COMMAND}" -E env "CARGO_TARGET_DIR=${TUNNELSCAN_CARGO_TARGET_DIR}"
          "${CARGO}" build --release --lib --bins --locked
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
  DEPENDS ${TUNNELSCAN_RUST_SOURCES} "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml" "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.lock"
  COMMENT "cargo build --release (libtunnelscan.a, the tunnelscan CLI; with the tests, the debug-panic copy)"
  USES_TERMINAL)
add_custom_target(tunnelscan_cargo ALL DEPENDS ${TUNNELSCAN_CARGO_LIBS})

# The native libraries a Rust static library needs on Linux
# (`cargo rustc -- --print native-static-libs`).
set(TUNNELSCAN_NATIVE_LIBS Threads::Threads ${CMAKE_DL_LIBS} m)

add_library(tunnelscan STATIC IMPORTED GLOBAL)
set_target_properties(tunnelscan PROPERTIES
  IMPORTED_LOCATION "${TUNNELSCAN_STATIC_LIB}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include"
  INTERFACE_LINK_LIBRARIES "${TUNNELSCAN_NATIVE_LIBS}")
add_dependencies(tunnelscan tunnelscan_cargo)
add_library(tunnelscan::tunnelscan ALIAS tunnelscan)
if(TUNNELSCAN_BUILD_TESTS)
  # Test-only: the library with tunnelscan_debug_force_panic (never installed).
  add_library(tunnelscan_debug_panic STATIC IMPORTED GLOBAL)
  set_target_properties(tunnelscan_debug_panic PROPERTIES
    IMPORTED_LOCATION "${TUNNELSCAN_TEST_STATIC_LIB}"
    INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include"
    INTERFACE_LINK_LIBRARIES "${TUNNELSCAN_NATIVE_LIBS}")
  add_dependencies(tunnelscan_debug_panic tunnelscan_cargo)
endif()

# Install: lib, headers, CMake package and pkg-config file.
install(FILES "${TUNNELSCAN_STATIC_LIB}" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(DIRECTORY include/ DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
set(TUNNELSCAN_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/tunnelscan")
configure_package_config_file(cmake/tunnelscanConfig.cmake.in
  "${CMAKE_BINARY_DIR}/tunnelscanConfig.cmake"
  INSTALL_DESTINATION "${TUNNELSCAN_CMAKE_DIR}"
  PATH_VARS CMAKE_INSTALL_LIBDIR CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file("${CMAKE_BINARY_DIR}/tunnelscanConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}" COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/tunnelscanConfig.cmake" "${CMAKE_BINARY_DIR}/tunnelscanConfigVersion.cmake"
  DESTINATION "${TUNNELSCAN_CMAKE_DIR}")
file(RELATIVE_PATH TUNNELSCAN_PC_UP "/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/")
set(TUNNELSCAN_PC_PREFIX "\${pcfiledir}/${TUNNELSCAN_PC_UP}")
configure_file(cmake/tunnelscan.pc.in "${CMAKE_BINARY_DIR}/tunnelscan.pc" @ONLY)
install(FILES "${CMAKE_BINARY_DIR}/tunnelscan.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")

# PCL: the registration cross-check, the SectionFilter test and example.
set(TUNNELSCAN_PCL_FOUND OFF)
if(TUNNELSCAN_WITH_PCL)
  find_package(PCL 1.10 QUIET COMPONENTS common registration io)
  if(PCL_FOUND)
    set(TUNNELSCAN_PCL_FOUND ON)
    message(STATUS "PCL ${PCL_VERSION} found: building the PCL cross-checks, benchmark and SectionFilter example")
  else()
    if(TUNNELSCAN_REQUIRE_ALL)
      message(FATAL_ERROR "PCL (common, registration, io) not found and TUNNELSCAN_TEST_DATA=required: run .ci/setup")
    endif()
    message(WARNING "PCL (common, registration, io) not found: the PCL cross-checks and the SectionFilter example are skipped")
  endif()
endif()

if(TUNNELSCAN_PCL_FOUND)
  add_executable(section_filter_example examples/section_filter_example.cpp)
  target_link_libraries(section_filter_example PRIVATE tunnelscan::tunnelscan ${PCL_LIBRARIES})
  target_include_directories(section_filter_example SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_options(section_filter_example PRIVATE -Wall -Wextra -Wpedantic -Werror)
  set_target_properties(section_filter_example PROPERTIES CXX_STANDARD 17)
endif()

if(TUNNELSCAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(TUNNELSCAN_BUILD_PDAL_PLUGIN)
  find_package(PDAL 2.8 CONFIG QUIET HINTS "${TUNNELSCAN_PDAL_PREFIX}")
  if(PDAL_FOUND)
    message(STATUS "PDAL ${PDAL_VERSION} found: building the PDAL plugin (filters.tunnelstation, filters.tunnelsection, filters.tunnelregister, filters.tunnelring)")
    add_subdirectory(pdal-plugin)
  elseif(TUNNELSCAN_REQUIRE_ALL)
    message(FATAL_ERROR "PDAL (>= 2.8) not found in ${TUNNELSCAN_PDAL_PREFIX} or the default prefixes, and "
      "TUNNELSCAN_TEST_DATA=required: the PDAL plugin must be built and tested (CI=true bash .ci/setup builds PDAL)")
  else()
    message(WARNING
      "\n*** PDAL (>= 2.8, CMake config) NOT FOUND: the PDAL plugin is SKIPPED. ***\n"
      "Everything else builds and is tested. To build the plugin, install PDAL and pass\n"
      "-DCMAKE_PREFIX_PATH=/path/to/pdal-prefix (see README, 'PDAL plugin').\n")
  endif()
endif()
