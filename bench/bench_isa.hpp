#pragma once
// What the per-instruction-set benchmark translation units provide.
#include <cstdint>
#include <type_traits>

#include <dtof/core/plan.hpp>
#include <dtof/kernels/detail/entry.hpp>

namespace dtof_bench {
namespace kd = dtof::kernels::detail;

/// The plan of every benchmark: 30 MHz, 1.5 ms exposures (k = 45 000, l = 45 001).
inline constexpr dtof::frequency_plan bench_plan = dtof::design<dtof::mhz(30), dtof::ms(1.5)>();

#define DTOF_BENCH_DECLARE(name)                                                                   \
    const kd::isa_table& folded_table_##name();                                                    \
    void roof_##name(const kd::row_job& job, int inputs, bool uint16_input);
DTOF_BENCH_DECLARE(sse2)
DTOF_BENCH_DECLARE(sse4_2)
DTOF_BENCH_DECLARE(avx2)
DTOF_BENCH_DECLARE(avx512bw)
#undef DTOF_BENCH_DECLARE
} // namespace dtof_bench
