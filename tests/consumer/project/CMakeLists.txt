# A tiny project that uses dtof the two ways a user would: an installed
# package (find_package) or a source tree (add_subdirectory).
cmake_minimum_required(VERSION 3.25)
project(dtof_consumer LANGUAGES CXX)
if(DTOF_SOURCE_DIR)
  add_subdirectory(${DTOF_SOURCE_DIR} dtof)
else()
  find_package(dtof 0.1 REQUIRED)
endif()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dtof::dtof)
