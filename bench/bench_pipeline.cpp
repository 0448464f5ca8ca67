// Whole-reconstruction benchmarks: dtof::reconstruct on noisy captures of the
// simulator (the "target" scene, the vga preset's sensor and light scaled to
// the frame), 160x120, 640x480 and 1024x1024, one thread and one per core.
// Each capture is rendered once, the first time a benchmark needs it, outside
// the timed loop.
//
//   three_seq_fit      3-subframe paper plan, sequential, model fit
//   quad_seq_fit       4-subframe quadrature plan, sequential, model fit
//   quad_checker_fit   4-subframe quadrature plan, checkerboard, model fit
//   three_seq_fit_reference, quad_seq_fit_reference
//                      the first two through the fit's reference implementation
//                      (pixel_fitter, reference_fit): the baseline, 160x120 only
//   quad_dual_closed   quadrature, dual_sensor exposed simultaneously: the
//                      closed form, sensor-1 planes resampled
//   quad_seq_closed    quadrature, sequential with simultaneous timing: the
//                      closed form on the raw planes as they stand
//   three_seq_align    3-subframe sequential with `align`; the ratio is
//                      requested so that the frame time is the alignment's
//                      and not the fit's
//   quad_dual_denoise  quad_dual_closed with `denoise` (the default denoiser of the
//                      closed forms: pooled measurements, docs/denoising.md)
//   quad_dual_denoise_nlm
//                      quad_dual_closed with `denoise` by the binning non-local means
//
// Names are reconstruct/<path>/<w>x<h>/threads:<n>. Counters: pixels/s,
// bytes/s (the capture's input planes: A - B, A + B), and per stage the
// milliseconds per frame of reconstruction::seconds (demultiplex_ms,
// noise_ms, align_ms, estimate_ms, denoise_ms, total_ms). The model fit is
// slow: its benchmarks stop after one frame once that frame takes longer than
// 0.1 s (--benchmark_filter='closed' skips them).
//
// io/write_result/<w>x<h> writes the quad_dual_closed result as a result
// folder (write_reconstruction, overwriting one temporary folder);
// io/read_capture/<w>x<h> reads the quad_dual_closed capture folder.
//
// bench/summarize_pipeline.py prints the tables of docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <dtof/io/capture.hpp>
#include <dtof/io/reconstruction.hpp>
#include <dtof/layout/registry.hpp>
#include <dtof/pipeline/pipeline.hpp>
#include <dtof/sim/sim.hpp>
#include <dtof/sim/write.hpp>

namespace {

using namespace dtof;

struct path_spec {
    const char* name;
    sim::plan_kind plan;
    const char* layout;
    bool simultaneous;
    bool fit; ///< the reconstruction is a model fit (slow)
    bool align;
    bool denoise;
    estimator_kind estimator;
    bool reference_fit = false; ///< the fit's reference implementation: the baseline of the fit
    denoise_method denoiser = denoise_method::automatic;
};

const path_spec paths[] = {
    {"three_seq_fit", sim::plan_kind::three, "sequential", false, true, false, false,
     estimator_kind::automatic},
    {"quad_seq_fit", sim::plan_kind::quadrature, "sequential", false, true, false, false,
     estimator_kind::automatic},
    {"quad_checker_fit", sim::plan_kind::quadrature, "checkerboard", false, true, false, false,
     estimator_kind::automatic},
    {"three_seq_fit_reference", sim::plan_kind::three, "sequential", false, true, false, false,
     estimator_kind::automatic, true},
    {"quad_seq_fit_reference", sim::plan_kind::quadrature, "sequential", false, true, false, false,
     estimator_kind::automatic, true},
    {"quad_dual_closed", sim::plan_kind::quadrature, "dual_sensor", true, false, false, false,
     estimator_kind::automatic},
    {"quad_seq_closed", sim::plan_kind::quadrature, "sequential", true, false, false, false,
     estimator_kind::automatic},
    {"three_seq_align", sim::plan_kind::three, "sequential", false, false, true, false,
     estimator_kind::ratio},
    {"quad_dual_denoise", sim::plan_kind::quadrature, "dual_sensor", true, false, false, true,
     estimator_kind::automatic},
    {"quad_dual_denoise_nlm", sim::plan_kind::quadrature, "dual_sensor", true, false, false, true,
     estimator_kind::automatic, false, denoise_method::binning_nlm},
};

struct rendered {
    sim::device dev;
    sim::simulation sim;
};

/// The capture of (plan, layout, timing) at w x h, rendered the first time it is asked for.
const rendered& capture_of(const path_spec& p, int w, int h) {
    static std::map<std::string, std::unique_ptr<rendered>> cache;
    const std::string key = std::string(sim::plan_name(p.plan)) + "/" + p.layout + "/" +
                            (p.simultaneous ? "simultaneous" : "spaced") + "/" + std::to_string(w) +
                            "x" + std::to_string(h);
    auto& slot = cache[key];
    if (slot) return *slot;
    auto preset = sim::vga();
    const double f = w / 640.0; // the vga field of view at any size
    preset.camera.width = w;
    preset.camera.height = h;
    preset.camera.intrinsics = {560.0 * f, (w - 1) / 2.0, (h - 1) / 2.0};
    sim::meta_request r;
    r.plan = make_plan(preset.frequency_hz, preset.exposure_s);
    r.subframes = p.plan;
    r.layout = p.layout;
    r.width = w;
    r.height = h;
    r.camera = preset.camera.intrinsics;
    r.timing.spacing_s = preset.subframe_spacing_s;
    r.timing.simultaneous = p.simultaneous;
    auto out = std::make_unique<rendered>();
    out->dev = sim::device{preset.camera, preset.sensor, preset.light};
    const capture_meta meta = sim::make_meta(r);
    sim::render_options options;
    options.noise = true;
    options.seed = 7;
    out->sim = sim::render(sim::make_scene("target"), out->dev, meta, layout_of(meta), options);
    slot = std::move(out);
    return *slot;
}

double input_bytes(const capture& c) {
    return 4.0 * static_cast<double>(c.raw.pixels.size() + c.intensity.pixels.size()) +
           2.0 * static_cast<double>(c.raw_dn.size());
}

reconstruct_options options_of(const path_spec& p, int threads) {
    reconstruct_options o;
    o.estimator = p.estimator;
    o.threads = threads;
    o.align = p.align;
    o.denoise = p.denoise;
    o.denoiser = p.denoiser;
    o.reference_fit = p.reference_fit;
    return o;
}

void set_rate_counters(benchmark::State& state, const capture& c) {
    const double pixels = static_cast<double>(c.meta.width) * c.meta.height;
    state.counters["pixels/s"] =
        benchmark::Counter(pixels, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["bytes/s"] =
        benchmark::Counter(input_bytes(c), benchmark::Counter::kIsIterationInvariantRate);
}

void bench_reconstruct(benchmark::State& state, const path_spec* p, int w, int h, int threads) {
    const rendered& r = capture_of(*p, w, h);
    const capture& cap = r.sim.cap;
    const reconstruct_options o = options_of(*p, threads);
    stage_timings sum;
    std::string label;
    for (auto _ : state) {
        reconstruction out = reconstruct(cap, o);
        benchmark::DoNotOptimize(out.velocity_mps.pixels.data());
        sum.demultiplex += out.seconds.demultiplex;
        sum.noise += out.seconds.noise;
        sum.align += out.seconds.align;
        sum.estimate += out.seconds.estimate;
        sum.denoise += out.seconds.denoise;
        sum.total += out.seconds.total;
        if (label.empty())
            label = to_string(out.used) + (out.used_kernels ? " (kernels)" : "") + ", " +
                    std::to_string(100 * out.valid() / (static_cast<std::size_t>(w) * h)) +
                    " % valid";
    }
    set_rate_counters(state, cap);
    auto ms = [](double s) {
        return benchmark::Counter(1e3 * s, benchmark::Counter::kAvgIterations);
    };
    state.counters["demultiplex_ms"] = ms(sum.demultiplex);
    state.counters["noise_ms"] = ms(sum.noise);
    state.counters["align_ms"] = ms(sum.align);
    state.counters["estimate_ms"] = ms(sum.estimate);
    state.counters["denoise_ms"] = ms(sum.denoise);
    state.counters["total_ms"] = ms(sum.total);
    state.SetLabel(label);
}

std::filesystem::path scratch(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("dtof_bench_pipeline_" + std::to_string(::getpid()) + "_" + name);
    return dir;
}

void bench_write_result(benchmark::State& state, int w, int h) {
    const path_spec& p = paths[5]; // quad_dual_closed
    const capture& cap = capture_of(p, w, h).sim.cap;
    const reconstruct_options o = options_of(p, 1);
    const reconstruction rec = reconstruct(cap, o);
    const nlohmann::json info = io::describe(rec, o);
    const auto dir = scratch("result_" + std::to_string(w) + "x" + std::to_string(h));
    for (auto _ : state)
        io::write_reconstruction(dir, rec, info, {}, true);
    std::filesystem::remove_all(dir);
    // what is written: 5 float maps and the reason map
    const double pixels = static_cast<double>(w) * h;
    state.counters["pixels/s"] =
        benchmark::Counter(pixels, benchmark::Counter::kIsIterationInvariantRate);
}

void bench_read_capture(benchmark::State& state, int w, int h) {
    const path_spec& p = paths[5]; // quad_dual_closed
    const rendered& r = capture_of(p, w, h);
    const auto dir = scratch("capture_" + std::to_string(w) + "x" + std::to_string(h));
    sim::write_simulation(dir, r.sim, r.dev, true);
    for (auto _ : state) {
        capture c = io::read_capture(dir);
        benchmark::DoNotOptimize(c.raw.pixels.data());
    }
    std::filesystem::remove_all(dir);
    set_rate_counters(state, r.sim.cap);
}

} // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    benchmark::AddCustomContext("dtof.hardware_concurrency", std::to_string(cores));
    std::vector<int> thread_counts{1};
    if (cores > 1) thread_counts.push_back(cores);
    const std::pair<int, int> sizes[] = {{160, 120}, {640, 480}, {1024, 1024}};
    for (const auto& p : paths)
        for (auto [w, h] : sizes)
            for (int t : thread_counts) {
                if (p.reference_fit && w > 160) continue; // tens of seconds a frame beyond

                const std::string name = std::string("reconstruct/") + p.name + "/" +
                                         std::to_string(w) + "x" + std::to_string(h) +
                                         "/threads:" + std::to_string(t);
                auto* b = benchmark::RegisterBenchmark(name.c_str(), bench_reconstruct, &p, w, h, t)
                              ->Unit(benchmark::kMillisecond)
                              ->UseRealTime();
                if (p.fit) b->MinTime(0.1);
            }
    for (auto [w, h] : sizes) {
        const std::string size = std::to_string(w) + "x" + std::to_string(h);
        benchmark::RegisterBenchmark(("io/write_result/" + size).c_str(), bench_write_result, w, h)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
        benchmark::RegisterBenchmark(("io/read_capture/" + size).c_str(), bench_read_capture, w, h)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
