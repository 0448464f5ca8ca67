// Folded-plan kernels and the memory roof for sse4_2 (compiled with its -m flags).
#define DTOF_BENCH_ARCH xsimd::sse4_2
#define DTOF_BENCH_NAME sse4_2
#include "isa_table.ipp"
