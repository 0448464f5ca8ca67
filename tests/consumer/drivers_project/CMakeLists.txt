# An installed dtof with its compiled driver component.
cmake_minimum_required(VERSION 3.25)
project(dtof_drivers_consumer LANGUAGES CXX)
find_package(dtof 0.1 REQUIRED COMPONENTS drivers)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dtof::drivers dtof::sim_camera)
