// Folded-plan kernels and the memory roof for avx512bw (compiled with its -m flags).
#define DTOF_BENCH_ARCH xsimd::avx512bw
#define DTOF_BENCH_NAME avx512bw
#include "isa_table.ipp"
