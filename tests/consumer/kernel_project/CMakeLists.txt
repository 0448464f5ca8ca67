# A kernel of one's own (tests/kernels/toy) compiled once per instruction set
# with dtof_add_isa_sources and dispatched at run time, through an installed
# dtof (find_package) or a source tree (add_subdirectory).
cmake_minimum_required(VERSION 3.25)
project(dtof_kernel_consumer LANGUAGES CXX)
if(DTOF_SOURCE_DIR)
  add_subdirectory(${DTOF_SOURCE_DIR} dtof)
else()
  find_package(dtof 0.1 REQUIRED COMPONENTS kernels)
endif()
set(toy ${CMAKE_CURRENT_SOURCE_DIR}/../../kernels/toy)
add_executable(consumer main.cpp)
target_include_directories(consumer PRIVATE ${toy})
target_link_libraries(consumer PRIVATE dtof::kernels_dispatch)
dtof_add_isa_sources(consumer ${toy}/toy_unit.cpp)
