// Folded-plan kernels for avx512bw (compiled with its -m flags).
#define DTOF_TEST_ARCH xsimd::avx512bw
#define DTOF_TEST_TABLE fixed_table_avx512bw
#include "fixed_table.ipp"
