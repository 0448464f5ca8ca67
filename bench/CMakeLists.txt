find_package(benchmark 1.5 QUIET)
dtof_require(benchmark_FOUND "Google Benchmark 1.5" libbenchmark-dev DTOF_BUILD_BENCH)

add_executable(dtof_bench_kernels bench_kernels.cpp)
target_link_libraries(dtof_bench_kernels PRIVATE dtof::dtof dtof::kernels_dispatch benchmark::benchmark)
# folded-plan kernels and the memory roof, one translation unit per instruction set
dtof_add_isa_sources(dtof_bench_kernels isa_unit.cpp)

# whole reconstructions on simulated captures, and the capture and result folders
if(DTOF_BUILD_IO)
  add_executable(dtof_bench_pipeline bench_pipeline.cpp)
  target_link_libraries(dtof_bench_pipeline PRIVATE dtof::io dtof::kernels_dispatch benchmark::benchmark)
endif()
