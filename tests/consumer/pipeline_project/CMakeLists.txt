# An installed dtof reconstructing a capture folder through its pipeline.
cmake_minimum_required(VERSION 3.25)
project(dtof_pipeline_consumer LANGUAGES CXX)
find_package(dtof 0.1 REQUIRED COMPONENTS io kernels)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dtof::io dtof::kernels_dispatch)
