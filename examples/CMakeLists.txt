foreach(ex quickstart custom_layout)
  add_executable(dtof_${ex} ${ex}.cpp)
  target_link_libraries(dtof_${ex} PRIVATE dtof::dtof)
endforeach()
if(DTOF_BUILD_TESTS AND TARGET dtof_quickstart)
  add_test(NAME example.quickstart COMMAND dtof_quickstart)
  set_tests_properties(example.quickstart PROPERTIES PASS_REGULAR_EXPRESSION "v = 12\\.0000")
endif()

# A capture folder to a result folder through the pipeline (needs dtof::io).
if(TARGET dtof::io)
  add_executable(dtof_reconstruct reconstruct.cpp)
  target_link_libraries(dtof_reconstruct PRIVATE dtof::io)
  if(TARGET dtof::kernels_dispatch)
    target_link_libraries(dtof_reconstruct PRIVATE dtof::kernels_dispatch)
  endif()
endif()

# README "Benchmark your own kernel" (needs Google Benchmark).
find_package(benchmark 1.5 QUIET)
if(benchmark_FOUND)
  add_executable(dtof_benchmark_kernel benchmark_kernel.cpp)
  target_link_libraries(dtof_benchmark_kernel PRIVATE dtof::dtof benchmark::benchmark)
  if(DTOF_BUILD_TESTS)
    add_test(NAME example.benchmark_kernel COMMAND dtof_benchmark_kernel --benchmark_min_time=0.01)
    set_tests_properties(example.benchmark_kernel PROPERTIES PASS_REGULAR_EXPRESSION "bench_kernel<")
  endif()
else()
  message(STATUS "dtof: Google Benchmark (libbenchmark-dev) not found; examples/benchmark_kernel.cpp is not built")
endif()
if(DTOF_BUILD_TESTS)
  add_test(NAME example.readme_benchmark_kernel
           COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
                   -DEXAMPLE=${CMAKE_CURRENT_SOURCE_DIR}/benchmark_kernel.cpp
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_matches.cmake)
endif()

# The dtof tool with a layout registered by the program (docs/layouts.md).
if(TARGET dtof_tool_cli)
  add_executable(dtof_mosaic_tool mosaic_tool.cpp)
  target_link_libraries(dtof_mosaic_tool PRIVATE dtof_tool_cli)
endif()
