// Folded-plan kernels for sse4_2 (compiled with its -m flags).
#define DTOF_TEST_ARCH xsimd::sse4_2
#define DTOF_TEST_TABLE fixed_table_sse4_2
#include "fixed_table.ipp"
