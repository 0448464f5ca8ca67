// The library's kernels for one instruction set: dtof_add_isa_sources compiles
// this file once per set of isas.def, with that set's flags.
#include <dtof/kernels/isa_unit.hpp>
#include <dtof/kernels/library_kernels.hpp>

DTOF_KERNELS_ISA_TABLE(dtof::kernels::library_kernels);
