#pragma once
// What the per-instruction-set benchmark translation units (isa_unit.cpp) provide.
#include <cstdint>

#include <dtof/core/plan.hpp>
#include <dtof/kernels/kernel.hpp>
#include <dtof/kernels/library_kernels.hpp>

namespace dtof_bench {
namespace dk = dtof::kernels;

/// The plan of every benchmark: 30 MHz, 1.5 ms exposures (k = 45 000, l = 45 001).
inline constexpr dtof::frequency_plan bench_plan = dtof::design<dtof::mhz(30), dtof::ms(1.5)>();
using folded = dk::folded_plan<bench_plan>;

/// The memory roof of every kernel: the same loads and stores, no arithmetic.
using roof_fn = void (*)(const dk::row_job&);
struct roof_table {
    roof_fn fn[dk::library_kernels::size][2]; ///< [kernel][sample: 0 float, 1 uint16]
};
/// Defined in isa_unit.cpp for each compiled instruction set.
template <class Isa>
const roof_table& roof_table_of();
} // namespace dtof_bench
