#pragma once
// Row functions with one signature for every kernel, sample type and
// alignment, so a table of them per instruction set can be built in a
// translation unit compiled for that instruction set (the runtime dispatch).
#include <cstdint>
#include <type_traits>

#include "../plan_constants.hpp"
#include "ops.hpp"
#include "row_loop.hpp"

namespace dtof::kernels::detail {

enum class kernel_id : int { ratio, phase, quadrature, corrected3, corrected4, count };

using row_fn = void (*)(const row_job&, const runtime_constants&, int y0, int y1);

/// The constants a row function computes with: the run-time ones it is given,
/// or a plan's folded ones (C = fixed_constants<plan>), which ignore them.
template <class C>
constexpr C constants_of(const runtime_constants& rc) {
    if constexpr (std::is_same_v<C, runtime_constants>)
        return rc;
    else
        return C{};
}

template <class A, class C, class Sample, bool Aligned>
void ratio_rows(const row_job& job, const runtime_constants& rc, int y0, int y1) {
    run_rows<A, Sample, Aligned>(ratio_op<C>{constants_of<C>(rc), job.min_magnitude, job.max_speed},
                                 job, y0, y1);
}
template <class A, class C, class Sample, bool Aligned>
void phase_rows(const row_job& job, const runtime_constants& rc, int y0, int y1) {
    run_rows<A, Sample, Aligned>(phase_op<C>{constants_of<C>(rc), job.min_magnitude, job.gain}, job,
                                 y0, y1);
}
template <class A, class C, class Sample, bool Aligned>
void quadrature_rows(const row_job& job, const runtime_constants& rc, int y0, int y1) {
    run_rows<A, Sample, Aligned>(
        quadrature_op<C>{constants_of<C>(rc), job.min_magnitude, job.max_speed, job.gain}, job, y0,
        y1);
}
template <class A, class C, class Sample, bool Aligned>
void corrected3_rows(const row_job& job, const runtime_constants& rc, int y0, int y1) {
    run_rows<A, Sample, Aligned>(corrected_op<C, false>{constants_of<C>(rc), job.min_magnitude,
                                                        job.max_speed, job.mid_minus_ref, job.gain},
                                 job, y0, y1);
}
template <class A, class C, class Sample, bool Aligned>
void corrected4_rows(const row_job& job, const runtime_constants& rc, int y0, int y1) {
    run_rows<A, Sample, Aligned>(corrected_op<C, true>{constants_of<C>(rc), job.min_magnitude,
                                                       job.max_speed, job.mid_minus_ref, job.gain},
                                 job, y0, y1);
}

/// The row function of kernel K.
template <kernel_id K, class A, class C, class Sample, bool Aligned>
void kernel_rows(const row_job& job, const runtime_constants& rc, int y0, int y1) {
    if constexpr (K == kernel_id::ratio)
        ratio_rows<A, C, Sample, Aligned>(job, rc, y0, y1);
    else if constexpr (K == kernel_id::phase)
        phase_rows<A, C, Sample, Aligned>(job, rc, y0, y1);
    else if constexpr (K == kernel_id::quadrature)
        quadrature_rows<A, C, Sample, Aligned>(job, rc, y0, y1);
    else if constexpr (K == kernel_id::corrected3)
        corrected3_rows<A, C, Sample, Aligned>(job, rc, y0, y1);
    else
        corrected4_rows<A, C, Sample, Aligned>(job, rc, y0, y1);
}

/// [kernel][sample: 0 float, 1 uint16][aligned: 0, 1]
struct isa_table {
    row_fn fn[static_cast<int>(kernel_id::count)][2][2];
    unsigned alignment; ///< bytes, for aligned loads
};

template <class A, class C, class Sample, kernel_id K>
constexpr void fill_kernel(isa_table& t, int s) {
    t.fn[static_cast<int>(K)][s][0] = &kernel_rows<K, A, C, Sample, false>;
    t.fn[static_cast<int>(K)][s][1] = &kernel_rows<K, A, C, Sample, true>;
}

template <class A, class C, class Sample>
constexpr void fill_sample(isa_table& t, int s) {
    fill_kernel<A, C, Sample, kernel_id::ratio>(t, s);
    fill_kernel<A, C, Sample, kernel_id::phase>(t, s);
    fill_kernel<A, C, Sample, kernel_id::quadrature>(t, s);
    fill_kernel<A, C, Sample, kernel_id::corrected3>(t, s);
    fill_kernel<A, C, Sample, kernel_id::corrected4>(t, s);
}

/// Every kernel for architecture A; C = runtime_constants (plans at run time)
/// or fixed_constants<plan> (one plan folded in).
template <class A, class C = runtime_constants>
constexpr isa_table make_isa_table() {
    isa_table t{};
    fill_sample<A, C, float>(t, 0);
    fill_sample<A, C, std::uint16_t>(t, 1);
    t.alignment = static_cast<unsigned>(A::alignment());
    return t;
}

} // namespace dtof::kernels::detail
