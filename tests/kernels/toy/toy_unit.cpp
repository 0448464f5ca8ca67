// The toy kernel for one instruction set (dtof_add_isa_sources compiles this
// file once per set with its flags).
#include <dtof/kernels/isa_unit.hpp>

#include "toy_kernel.hpp"

DTOF_KERNELS_ISA_TABLE(toy::toy_kernels);
