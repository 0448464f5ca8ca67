// Pixel kernels for sse4_2 (compiled with its -m flags by CMakeLists.txt).
#define DTOF_KERNELS_ARCH xsimd::sse4_2
#define DTOF_KERNELS_TABLE table_sse4_2
#include "isa_table.ipp"
