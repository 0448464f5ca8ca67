// Folded-plan kernels and the memory roof for sse2 (compiled with its -m flags).
#define DTOF_BENCH_ARCH xsimd::sse2
#define DTOF_BENCH_NAME sse2
#include "isa_table.ipp"
