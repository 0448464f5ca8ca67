// Pixel-kernel benchmarks, generated from library_kernels: every kernel,
// float32 and uint16 input, 160x120, 640x480 and 1024x1024 frames,
// single-threaded (dtof/kernels/synthetic.hpp frames):
//
//   reference         the scalar double-precision std:: reference
//   dispatched/<isa>  the run-time-plan kernels of dtof::kernels_dispatch
//   folded/<isa>      the same kernels with the plan a template argument
//   roof/<isa>        the same loads and stores with no arithmetic
//   dispatched/<isa>/threads:2, roof/<isa>/threads:2
//                     the same on two threads (a kernels::row_pool: one band of
//                     rows each), 1024x1024 and the widest instruction set only
//
// Names are <kernel>/<f32|u16>/<w>x<h>/<variant>[/<isa>], e.g.
// corrected4/f32/640x480/dispatched/avx512bw; --benchmark_filter='^corrected'
// runs the velocity-corrected depth only. Counters: pixels/s and bytes/s
// (inputs read plus outputs written). Run with --benchmark_format=json for
// machine-readable output; bench/summarize.py turns that into the table of
// docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include <dtof/kernels/dispatch.hpp>
#include <dtof/kernels/reference.hpp>
#include <dtof/kernels/row_pool.hpp>
#include <dtof/kernels/synthetic.hpp>

#include "bench_isa.hpp"

namespace {

using namespace dtof;
using namespace dtof::kernels;
using dtof_bench::bench_plan;

constexpr double t_mid = 0.75e-3; // homodyne midpoint, t_ref = 0

template <class K>
kernel_arguments<K> arguments() {
    kernel_arguments<K> a{};
    if constexpr (std::is_same_v<kernel_arguments<K>, time_shift>) a.mid_minus_ref_s = t_mid;
    return a;
}

template <class K, class S>
void set_counters(benchmark::State& state, int w, int h, const std::string& label) {
    const double pixels = double(w) * h;
    state.counters["pixels/s"] =
        benchmark::Counter(pixels, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["bytes/s"] =
        benchmark::Counter(pixels * synthetic_frame<S>::template bytes_per_pixel<K>(),
                           benchmark::Counter::kIsIterationInvariantRate);
    state.SetLabel(label);
}

template <class K, class S>
void bench_reference(benchmark::State& state, int w, int h) {
    synthetic_frame<S> f(w, h, bench_plan);
    const auto in = f.template planes<K>();
    const auto out = f.template maps<K>();
    for (auto _ : state) {
        reference::run<K>(bench_plan, in, out, f.options, arguments<K>());
        benchmark::ClobberMemory();
    }
    set_counters<K, S>(state, w, h, "scalar");
}

template <class K, class S>
void bench_dispatched(benchmark::State& state, int w, int h, isa which) {
    synthetic_frame<S> f(w, h, bench_plan);
    const auto in = f.template planes<K>();
    const auto out = f.template maps<K>();
    const auto pc = plan_constants::of(bench_plan);
    for (auto _ : state) {
        dispatched::run<K>(pc, in, out, f.options, which, arguments<K>());
        benchmark::ClobberMemory();
    }
    set_counters<K, S>(state, w, h, std::string(isa_name(which)));
}

/// The folded-plan table of `which`: the job is made once, only the rows are timed.
template <class K, class S>
void bench_folded(benchmark::State& state, int w, int h, isa which,
                  const kernel_table<library_kernels>* t) {
    synthetic_frame<S> f(w, h, bench_plan);
    const auto pc = plan_constants::of(bench_plan);
    const auto job = make_row_job<K>(f.template planes<K>(), f.template maps<K>(), f.options,
                                     t->alignment, arguments<K>());
    for (auto _ : state) {
        run_row_job<S>(t->template of<K>(), pc, job, f.options);
        benchmark::ClobberMemory();
    }
    set_counters<K, S>(state, w, h, std::string(isa_name(which)));
}

template <class K, class S>
void bench_roof(benchmark::State& state, int w, int h, isa which, dtof_bench::roof_fn roof) {
    synthetic_frame<S> f(w, h, bench_plan);
    const auto job = make_row_job<K>(f.template planes<K>(), f.template maps<K>(), f.options, 64,
                                     arguments<K>());
    for (auto _ : state) {
        roof(job);
        benchmark::ClobberMemory();
    }
    set_counters<K, S>(state, w, h, std::string(isa_name(which)));
}

/// Rows [y0, y1) of a job.
template <class S>
row_job band_of(const row_job& job, int y0, int y1) {
    row_job b = job;
    b.height = y1 - y0;
    for (int i = 0; i < dtof::kernels::detail::max_planes; ++i) {
        if (b.in[i]) b.in[i] = static_cast<const S*>(job.in[i]) + y0 * job.in_stride[i];
        if (b.out[i]) b.out[i] = job.out[i] + y0 * job.out_stride[i];
    }
    if (b.reason) b.reason = job.reason + y0 * job.reason_stride;
    if (b.mask) b.mask = job.mask + y0 * job.mask_stride;
    return b;
}

/// The dispatched kernel on a pool of `threads` (the calling thread included).
template <class K, class S>
void bench_dispatched_pool(benchmark::State& state, int w, int h, isa which, unsigned threads) {
    synthetic_frame<S> f(w, h, bench_plan);
    const auto in = f.template planes<K>();
    const auto out = f.template maps<K>();
    const auto pc = plan_constants::of(bench_plan);
    row_pool pool(threads);
    pixel_options o = f.options;
    o.pool = &pool;
    for (auto _ : state) {
        dispatched::run<K>(pc, in, out, o, which, arguments<K>());
        benchmark::ClobberMemory();
    }
    set_counters<K, S>(state, w, h, std::string(isa_name(which)));
}

/// The memory roof on a pool of `threads`, one band of rows each.
template <class K, class S>
void bench_roof_pool(benchmark::State& state, int w, int h, isa which, dtof_bench::roof_fn roof,
                     unsigned threads) {
    synthetic_frame<S> f(w, h, bench_plan);
    const auto job = make_row_job<K>(f.template planes<K>(), f.template maps<K>(), f.options, 64,
                                     arguments<K>());
    row_pool pool(threads);
    for (auto _ : state) {
        pool.run(job.height, [&](int y0, int y1) { roof(band_of<S>(job, y0, y1)); });
        benchmark::ClobberMemory();
    }
    set_counters<K, S>(state, w, h, std::string(isa_name(which)));
}

struct isa_parts {
    isa set;
    const kernel_table<library_kernels>* folded;
    const dtof_bench::roof_table* roof;
};

/// The instruction sets this binary compiled (dtof_add_isa_sources) and this CPU runs.
std::vector<isa_parts> bench_isas() {
    std::vector<isa_parts> v;
    for_each_isa(isa_units{}, [&]<class I>() {
        if (cpu_supports(I::value))
            v.push_back({I::value, &isa_table<library_kernels, I, dtof_bench::folded>(),
                         &dtof_bench::roof_table_of<I>()});
    });
    return v;
}

template <class K, class S>
void register_kernel(const char* sample, int w, int h) {
    const std::string base = std::string(K::name) + "/" + sample + "/" + std::to_string(w) + "x" +
                             std::to_string(h) + "/";
    benchmark::RegisterBenchmark((base + "reference").c_str(), bench_reference<K, S>, w, h)
        ->Unit(benchmark::kMicrosecond);
    const auto parts = bench_isas();
    for (const auto& p : parts) {
        const std::string n(isa_name(p.set));
        benchmark::RegisterBenchmark((base + "dispatched/" + n).c_str(), bench_dispatched<K, S>, w,
                                     h, p.set)
            ->Unit(benchmark::kMicrosecond);
        benchmark::RegisterBenchmark((base + "folded/" + n).c_str(), bench_folded<K, S>, w, h,
                                     p.set, p.folded)
            ->Unit(benchmark::kMicrosecond);
    }
    if (!parts.empty()) { // the roof with the widest vectors this CPU has
        const auto& p = parts.back();
        const auto roof =
            p.roof->fn[kernel_index<K, library_kernels>][std::is_same_v<S, std::uint16_t> ? 1 : 0];
        benchmark::RegisterBenchmark((base + "roof/" + std::string(isa_name(p.set))).c_str(),
                                     bench_roof<K, S>, w, h, p.set, roof)
            ->Unit(benchmark::kMicrosecond);
        if (w == 1024) {
            const std::string n(isa_name(p.set));
            benchmark::RegisterBenchmark((base + "dispatched/" + n + "/threads:2").c_str(),
                                         bench_dispatched_pool<K, S>, w, h, p.set, 2u)
                ->Unit(benchmark::kMicrosecond)
                ->UseRealTime();
            benchmark::RegisterBenchmark((base + "roof/" + n + "/threads:2").c_str(),
                                         bench_roof_pool<K, S>, w, h, p.set, roof, 2u)
                ->Unit(benchmark::kMicrosecond)
                ->UseRealTime();
        }
    }
}

} // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::AddCustomContext("dtof.best_isa", std::string(isa_name(best_isa())));
    for_each_kernel(library_kernels{}, [&]<class K>() {
        for (auto [w, h] : {std::pair{160, 120}, std::pair{640, 480}, std::pair{1024, 1024}}) {
            register_kernel<K, float>("f32", w, h);
            register_kernel<K, std::uint16_t>("u16", w, h);
        }
    });
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
