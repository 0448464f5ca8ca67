// Pixel kernels for native (compiled with its -m flags by CMakeLists.txt).
#define DTOF_KERNELS_ARCH xsimd::default_arch
#define DTOF_KERNELS_TABLE table_native
#include "isa_table.ipp"
