find_package(doctest 2.4 QUIET)
if(NOT doctest_FOUND)
  message(FATAL_ERROR
    "dtof: DTOF_BUILD_TESTS is ON but doctest 2.4 or later was not found; the test suite needs it.\n"
    "Install it (Debian package doctest-dev), or configure with -DDTOF_BUILD_TESTS=OFF.")
endif()

add_library(dtof_doctest_main STATIC doctest_main.cpp)
target_link_libraries(dtof_doctest_main PUBLIC doctest::doctest)
target_compile_features(dtof_doctest_main PUBLIC cxx_std_20)

# dtof_add_test(NAME SOURCES a.cpp b.cpp LIBS dtof::dtof ...): one doctest
# executable registered in ctest under NAME.
function(dtof_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE dtof_doctest_main ${T_LIBS})
  target_compile_definitions(${name} PRIVATE DTOF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_test(NAME ${name} COMMAND ${name})
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

set(DTOF_TEST_AREAS "core;estimate;pipeline;calibrate;denoise;align;compile_fail;consumer;io;sim;layout;kernels;drivers;cli;examples;fuzz"
    CACHE STRING "Test folders to build (all by default)")
foreach(area IN LISTS DTOF_TEST_AREAS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
