// Benchmark your own kernel: any kernel descriptor (the library's, library_kernels.hpp,
// or one of your own, kernel.hpp) on a synthetic frame, header-only, with the
// instruction set this file is compiled for. README "Benchmark your own kernel".
#include <benchmark/benchmark.h>
#include <dtof/kernels/pixel_kernels.hpp>
#include <dtof/kernels/synthetic.hpp>

using namespace dtof;
using namespace dtof::kernels;
constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();

template <class K, class Sample>
void bench_kernel(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    synthetic_frame<Sample> f(w, h, plan); // h0, h90, m0, m90 of a plausible scene
    const auto in = f.template planes<K>();
    const auto out = f.template maps<K>();
    for (auto _ : state) {
        kernels::run<K, plan>(xsimd::default_arch{}, in, out, f.options);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * w * h); // pixels
    state.SetBytesProcessed(state.iterations() * std::int64_t(w) * h *
                            std::int64_t(synthetic_frame<Sample>::template bytes_per_pixel<K>()));
}
BENCHMARK(bench_kernel<phase_depth_kernel, float>)->Args({640, 480});
BENCHMARK(bench_kernel<corrected_depth4_kernel, std::uint16_t>)->Args({640, 480});
BENCHMARK_MAIN();
