// Pixel kernels for sse2 (compiled with its -m flags by CMakeLists.txt).
#define DTOF_KERNELS_ARCH xsimd::sse2
#define DTOF_KERNELS_TABLE table_sse2
#include "isa_table.ipp"
