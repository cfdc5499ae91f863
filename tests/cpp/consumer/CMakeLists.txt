# A project that uses an installed tunnelscan, as README "Using from C and C++" shows.
cmake_minimum_required(VERSION 3.16)
project(tunnelscan_consumer LANGUAGES CXX)
find_package(tunnelscan 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tunnelscan::tunnelscan)
set_target_properties(consumer PROPERTIES CXX_STANDARD 17)
