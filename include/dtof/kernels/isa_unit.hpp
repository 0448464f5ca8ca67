// Included first by a translation unit compiled for one instruction set: CMake's
// dtof_add_isa_sources compiles such a file once per instruction set with that
// set's flags (isas.def) and DTOF_ISA_NAME defined. DTOF_ISA is then that
// set's descriptor (dtof::kernels::isas::<name>) and
//
//   DTOF_KERNELS_ISA_TABLE(List);           the table of List, plans at run time
//   DTOF_KERNELS_ISA_TABLE(List, C);        ... with C = dtof::kernels::folded_plan<plan>
//
// defines dtof::kernels::isa_table<List, DTOF_ISA[, C]>() for the dispatcher.
// Keep such a file to templates instantiated on DTOF_ISA::arch: any other
// inline function it emitted would be compiled with this set's flags and might
// be the copy the linker keeps.
#ifndef DTOF_KERNELS_ISA_UNIT_HPP
#define DTOF_KERNELS_ISA_UNIT_HPP

#if !defined(DTOF_ISA_NAME)
#error "dtof/kernels/isa_unit.hpp: compile this file through dtof_add_isa_sources (CMake), which defines DTOF_ISA_NAME"
#endif

// GCC 12's own AVX-512 intrinsics headers trip -Wuninitialized once inlined
// (_mm512_undefined_* used on purpose; GCC bug 105593): not our code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "isa.hpp"
#include "kernel.hpp"

#define DTOF_ISA ::dtof::kernels::isas::DTOF_ISA_NAME

namespace dtof::kernels {
template <class List, class Isa, class C>
const kernel_table<List>& isa_table() {
    static_assert(Isa::arch::supported(),
                  "dtof::kernels: this translation unit must be compiled with the instruction "
                  "set's flags (isas.def), as dtof_add_isa_sources does");
    static constexpr kernel_table<List> table = make_kernel_table<List, typename Isa::arch, C>();
    return table;
}
} // namespace dtof::kernels

#define DTOF_KERNELS_ISA_TABLE(...) DTOF_KERNELS_ISA_TABLE_(__VA_ARGS__, ::dtof::kernels::runtime_plan, )
#define DTOF_KERNELS_ISA_TABLE_(List, C, ...)                                                      \
    template const ::dtof::kernels::kernel_table<List>& ::dtof::kernels::isa_table<List, DTOF_ISA, C>()

#endif
