// Folded-plan kernels and the memory roof for avx2 (compiled with its -m flags).
#define DTOF_BENCH_ARCH xsimd::fma3<xsimd::avx2>
#define DTOF_BENCH_NAME avx2
#include "isa_table.ipp"
