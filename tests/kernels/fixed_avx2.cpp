// Folded-plan kernels for avx2 (compiled with its -m flags).
#define DTOF_TEST_ARCH xsimd::fma3<xsimd::avx2>
#define DTOF_TEST_TABLE fixed_table_avx2
#include "fixed_table.ipp"
