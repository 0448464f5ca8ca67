// Included by isa_<name>.cpp with DTOF_BENCH_ARCH and DTOF_BENCH_NAME defined:
// for one instruction set, every kernel with the benchmark plan folded in, and
// the memory roof (the same loads and stores as a kernel, no arithmetic).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "bench_isa.hpp"

namespace dtof_bench {

#define DTOF_BENCH_CAT2(a, b) a##b
#define DTOF_BENCH_CAT(a, b) DTOF_BENCH_CAT2(a, b)

namespace {
template <class A, class Sample, int NI, int NO>
void roof_rows(const kd::row_job& job, int y0, int y1) {
    using B = xsimd::batch<float, A>;
    constexpr int N = static_cast<int>(B::size);
    for (int y = y0; y < y1; ++y) {
        const Sample* in[NI];
        float* out[NO];
        for (int i = 0; i < NI; ++i)
            in[i] = static_cast<const Sample*>(job.in[i]) + y * job.in_stride[i];
        for (int o = 0; o < NO; ++o)
            out[o] = job.out[o] + y * job.out_stride[o];
        std::uint8_t* reason = job.reason + y * job.reason_stride;
        for (int x = 0; x + N <= job.width; x += N) {
            B v[NI];
            for (int i = 0; i < NI; ++i) {
                if constexpr (std::is_same_v<Sample, float>)
                    v[i] = B::load_aligned(in[i] + x);
                else
                    v[i] = kd::widen_u16<A>(in[i] + x);
            }
            for (int o = 0; o < NO; ++o)
                v[o % NI].store_aligned(out[o] + x);
            kd::narrow_store_u8<A>(B(0.0f), reason + x);
        }
    }
}
} // namespace

const kd::isa_table& DTOF_BENCH_CAT(folded_table_, DTOF_BENCH_NAME)() {
    static constexpr auto table =
        kd::make_isa_table<DTOF_BENCH_ARCH, kd::fixed_constants<bench_plan>>();
    return table;
}

void DTOF_BENCH_CAT(roof_, DTOF_BENCH_NAME)(const kd::row_job& job, int inputs, bool uint16_input) {
    using A = DTOF_BENCH_ARCH;
    if (uint16_input)
        inputs == 3 ? roof_rows<A, std::uint16_t, 3, 4>(job, 0, job.height)
                    : roof_rows<A, std::uint16_t, 4, 4>(job, 0, job.height);
    else
        inputs == 3 ? roof_rows<A, float, 3, 4>(job, 0, job.height)
                    : roof_rows<A, float, 4, 4>(job, 0, job.height);
}

} // namespace dtof_bench
