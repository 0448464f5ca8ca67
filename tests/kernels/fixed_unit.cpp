// The library's kernels with the test plan folded in, for one instruction set
// (compiled once per set by dtof_add_isa_sources).
#include <dtof/kernels/isa_unit.hpp>
#include <dtof/kernels/library_kernels.hpp>

#include "test_plan.hpp"

namespace kt {
using folded = dtof::kernels::folded_plan<test_plan>;
}
DTOF_KERNELS_ISA_TABLE(dtof::kernels::library_kernels, kt::folded);
