// Pixel-kernel benchmarks: the velocity-corrected depth of the 3-subframe
// (h0, m0, m90) and 4-subframe (h0, h90, m0, m90) plans, float32 and uint16
// input, 160x120, 640x480 and 1024x1024 frames, single-threaded:
//
//   reference         the scalar double-precision std:: reference
//   dispatched/<isa>  the run-time-plan kernels of dtof::kernels_dispatch
//   folded/<isa>      the same kernels with the plan a template argument
//   roof/<isa>        the same loads and stores with no arithmetic
//
// Counters: pixels/s and bytes/s (inputs read plus outputs written). Run with
// --benchmark_format=json for machine-readable output; bench/summarize.py
// turns that into the table of docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <dtof/kernels/detail/prepare.hpp>
#include <dtof/kernels/detail/run_table.hpp>
#include <dtof/kernels/dispatch.hpp>
#include <dtof/kernels/reference.hpp>
#include <dtof/model/forward.hpp>
#include <xsimd/xsimd.hpp>

#include "bench_isa.hpp"

namespace {

using namespace dtof;
using namespace dtof::kernels;
using dtof_bench::bench_plan;
namespace kd = dtof::kernels::detail;

template <class T>
using aligned_vector = std::vector<T, xsimd::aligned_allocator<T, 64>>;

/// One frame of inputs (4 planes; the 3-subframe kernel reads h0, m0, m90) and outputs.
template <class S>
struct frame {
    int w, h;
    aligned_vector<S> in[4]; // h0, h90, m0, m90
    aligned_vector<float> out[4];
    aligned_vector<std::uint8_t> reason;
    pixel_options opt;

    frame(int width, int height) : w(width), h(height) {
        const std::size_t n = std::size_t(w) * h;
        for (auto& p : in)
            p.resize(n);
        for (auto& p : out)
            p.resize(n);
        reason.resize(n);
        if constexpr (std::is_same_v<S, std::uint16_t>) {
            opt.gain_e_per_dn = 0.5f;
            opt.offset_dn = 32768.0f;
        }
        opt.max_speed_mps = 200.0f;
        // A physically plausible scene: 96 % valid pixels, the rest dark (zero signal).
        const auto model = sinusoidal_model(bench_plan, 2e4 / (0.5 * bench_plan.exposure_s()));
        std::mt19937 g(42);
        std::uniform_real_distribution<double> d(0.3, 4.6), v(-80.0, 80.0), a(0.05, 0.7),
            dark(0.0, 1.0);
        const double fh = bench_plan.heterodyne_hz(), fg = bench_plan.illumination_hz();
        for (std::size_t i = 0; i < n; ++i) {
            const auto light =
                received_light::colocated(dark(g) < 0.04 ? 0.0 : a(g), 0.2, d(g), v(g), 0.0);
            const double e[4] = {model.difference(model.window(fh, 0.0, 0.0), light),
                                 model.difference(model.window(fh, pi / 2, 0.0), light),
                                 model.difference(model.window(fg, 0.0, 0.0), light),
                                 model.difference(model.window(fg, pi / 2, 0.0), light)};
            for (int k = 0; k < 4; ++k) {
                if constexpr (std::is_same_v<S, float>)
                    in[k][i] = static_cast<float>(e[k]);
                else
                    in[k][i] = static_cast<std::uint16_t>(std::lround(e[k] / 0.5 + 32768.0));
            }
        }
    }
    image_view<const S> iv(int k) const { return {in[k].data(), w, h}; }
    corrected_maps maps() {
        return {{out[0].data(), w, h},
                {out[1].data(), w, h},
                {out[2].data(), w, h},
                {out[3].data(), w, h},
                {reason.data(), w, h}};
    }
    ratio_depth_planes<S> planes3() const { return {iv(0), iv(2), iv(3)}; }
    quadrature_planes<S> planes4() const { return {iv(0), iv(1), iv(2), iv(3)}; }
};

constexpr double t_mid = 0.75e-3; // homodyne midpoint, t_ref = 0

template <class S>
void set_counters(benchmark::State& state, int w, int h, int subframes, const std::string& label) {
    const double pixels = double(w) * h;
    const double bytes = pixels * (subframes * double(sizeof(S)) + 4 * sizeof(float) + 1);
    state.counters["pixels/s"] =
        benchmark::Counter(pixels, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["bytes/s"] =
        benchmark::Counter(bytes, benchmark::Counter::kIsIterationInvariantRate);
    state.SetLabel(label);
}

template <class S>
void bench_reference(benchmark::State& state, int w, int h, int subframes) {
    frame<S> f(w, h);
    const auto m = f.maps();
    for (auto _ : state) {
        if (subframes == 3)
            reference::corrected_depth(bench_plan, f.planes3(), m, t_mid, f.opt);
        else
            reference::corrected_depth(bench_plan, f.planes4(), m, t_mid, f.opt);
        benchmark::ClobberMemory();
    }
    set_counters<S>(state, w, h, subframes, "scalar");
}

template <class S>
void bench_dispatched(benchmark::State& state, int w, int h, int subframes, isa which) {
    frame<S> f(w, h);
    const auto m = f.maps();
    const auto pc = plan_constants::of(bench_plan);
    for (auto _ : state) {
        if (subframes == 3)
            dispatched::corrected_depth(pc, f.planes3(), m, t_mid, f.opt, which);
        else
            dispatched::corrected_depth(pc, f.planes4(), m, t_mid, f.opt, which);
        benchmark::ClobberMemory();
    }
    set_counters<S>(state, w, h, subframes, std::string(isa_name(which)));
}

template <class S>
void bench_folded(benchmark::State& state, int w, int h, int subframes, isa which,
                  const kd::isa_table* t) {
    frame<S> f(w, h);
    const auto m = f.maps();
    const auto pc = plan_constants::of(bench_plan);
    const bool u16 = std::is_same_v<S, std::uint16_t>;
    const auto job = subframes == 3 ? kd::corrected_job(f.planes3(), m, t_mid, f.opt, t->alignment)
                                    : kd::corrected_job(f.planes4(), m, t_mid, f.opt, t->alignment);
    const auto id = subframes == 3 ? kd::kernel_id::corrected3 : kd::kernel_id::corrected4;
    for (auto _ : state) {
        kd::run_table(*t, id, u16, pc, job, f.opt);
        benchmark::ClobberMemory();
    }
    set_counters<S>(state, w, h, subframes, std::string(isa_name(which)));
}

using roof_fn = void (*)(const kd::row_job&, int, bool);

template <class S>
void bench_roof(benchmark::State& state, int w, int h, int subframes, isa which, roof_fn roof) {
    frame<S> f(w, h);
    const auto m = f.maps();
    const auto job = subframes == 3 ? kd::corrected_job(f.planes3(), m, t_mid, f.opt, 64)
                                    : kd::corrected_job(f.planes4(), m, t_mid, f.opt, 64);
    for (auto _ : state) {
        roof(job, subframes, std::is_same_v<S, std::uint16_t>);
        benchmark::ClobberMemory();
    }
    set_counters<S>(state, w, h, subframes, std::string(isa_name(which)));
}

struct isa_parts {
    isa set;
    const kd::isa_table* folded;
    roof_fn roof;
};

std::vector<isa_parts> bench_isas() {
    std::vector<isa_parts> v;
    auto add = [&](isa i, const kd::isa_table* t, roof_fn r) {
        if (cpu_supports(i)) v.push_back({i, t, r});
    };
#if DTOF_BENCH_HAVE_SSE2
    add(isa::sse2, &dtof_bench::folded_table_sse2(), &dtof_bench::roof_sse2);
#endif
#if DTOF_BENCH_HAVE_SSE4_2
    add(isa::sse4_2, &dtof_bench::folded_table_sse4_2(), &dtof_bench::roof_sse4_2);
#endif
#if DTOF_BENCH_HAVE_AVX2
    add(isa::avx2, &dtof_bench::folded_table_avx2(), &dtof_bench::roof_avx2);
#endif
#if DTOF_BENCH_HAVE_AVX512BW
    add(isa::avx512bw, &dtof_bench::folded_table_avx512bw(), &dtof_bench::roof_avx512bw);
#endif
    (void)add;
    return v;
}

template <class S>
void register_all(const char* sample, int w, int h, int subframes) {
    const std::string base = "corrected" + std::to_string(subframes) + "/" + sample + "/" +
                             std::to_string(w) + "x" + std::to_string(h) + "/";
    benchmark::RegisterBenchmark((base + "reference").c_str(), bench_reference<S>, w, h, subframes)
        ->Unit(benchmark::kMicrosecond);
    const auto parts = bench_isas();
    for (const auto& p : parts) {
        const std::string n(isa_name(p.set));
        benchmark::RegisterBenchmark((base + "dispatched/" + n).c_str(), bench_dispatched<S>, w, h,
                                     subframes, p.set)
            ->Unit(benchmark::kMicrosecond);
        benchmark::RegisterBenchmark((base + "folded/" + n).c_str(), bench_folded<S>, w, h,
                                     subframes, p.set, p.folded)
            ->Unit(benchmark::kMicrosecond);
    }
    if (!parts.empty()) // the roof with the widest vectors this CPU has
        benchmark::RegisterBenchmark(
            (base + "roof/" + std::string(isa_name(parts.back().set))).c_str(), bench_roof<S>, w, h,
            subframes, parts.back().set, parts.back().roof)
            ->Unit(benchmark::kMicrosecond);
}

} // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::AddCustomContext("dtof.best_isa", std::string(isa_name(best_isa())));
    for (int subframes : {3, 4})
        for (auto [w, h] : {std::pair{160, 120}, std::pair{640, 480}, std::pair{1024, 1024}}) {
            register_all<float>("f32", w, h, subframes);
            register_all<std::uint16_t>("u16", w, h, subframes);
        }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
