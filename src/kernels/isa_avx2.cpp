// Pixel kernels for avx2 (compiled with its -m flags by CMakeLists.txt).
#define DTOF_KERNELS_ARCH xsimd::fma3<xsimd::avx2>
#define DTOF_KERNELS_TABLE table_avx2
#include "isa_table.ipp"
