// Folded-plan kernels for sse2 (compiled with its -m flags).
#define DTOF_TEST_ARCH xsimd::sse2
#define DTOF_TEST_TABLE fixed_table_sse2
#include "fixed_table.ipp"
