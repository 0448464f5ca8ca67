// For one instruction set (compiled once per set by dtof_add_isa_sources):
// every kernel with the benchmark plan folded in, and the memory roof (the
// same loads and stores as a kernel, no arithmetic).
#include <dtof/kernels/isa_unit.hpp>

#include <type_traits>

#include "bench_isa.hpp"

namespace dtof_bench {

namespace {
template <class A, class Sample, int NI, int NO>
void roof_rows(const dk::row_job& job) {
    using B = xsimd::batch<float, A>;
    constexpr int N = static_cast<int>(B::size);
    for (int y = 0; y < job.height; ++y) {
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
                    v[i] = dk::detail::widen_u16<A>(in[i] + x);
            }
            for (int o = 0; o < NO; ++o)
                v[o % NI].store_aligned(out[o] + x);
            dk::detail::narrow_store_u8<A>(B(0.0f), reason + x);
        }
    }
}
} // namespace

template <class Isa>
const roof_table& roof_table_of() {
    static constexpr roof_table table = [] {
        roof_table t{};
        std::size_t i = 0;
        dk::for_each_kernel(dk::library_kernels{}, [&]<class K>() {
            using A = typename Isa::arch;
            t.fn[i][0] = &roof_rows<A, float, dk::kernel_inputs<K>, dk::kernel_outputs<K>>;
            t.fn[i][1] = &roof_rows<A, std::uint16_t, dk::kernel_inputs<K>, dk::kernel_outputs<K>>;
            ++i;
        });
        return t;
    }();
    return table;
}
template const roof_table& roof_table_of<DTOF_ISA>();

} // namespace dtof_bench

DTOF_KERNELS_ISA_TABLE(dtof::kernels::library_kernels, dtof_bench::folded);
