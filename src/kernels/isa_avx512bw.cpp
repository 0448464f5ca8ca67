// Pixel kernels for avx512bw (compiled with its -m flags by CMakeLists.txt).
#define DTOF_KERNELS_ARCH xsimd::avx512bw
#define DTOF_KERNELS_TABLE table_avx512bw
#include "isa_table.ipp"
