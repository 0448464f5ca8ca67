// dtof reconstruct: a capture folder to a result folder (velocity, depth,
// amplitude as .npy and .png, result.json), with the error against the
// truth when the capture has one.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/io/result.hpp"
#include "progress.hpp"
#include "reconstruction.hpp"

namespace dtof::tool {

int run_reconstruct(const reconstruct_args& a, std::ostream& out, std::ostream& err) {
    reconstruct_options options;
    try {
        options.estimator = estimator_of(a.estimator);
    } catch (const domain_error& e) {
        throw usage_error(e.what());
    }
    if (!(a.min_snr >= 0))
        throw usage_error("--min-snr must be >= 0, got " + std::to_string(a.min_snr));
    if (!(a.max_speed_mps > 0))
        throw usage_error("--max-speed must be > 0 m/s, got " + std::to_string(a.max_speed_mps));
    if (a.threads < 0)
        throw usage_error("--threads must be >= 0, got " + std::to_string(a.threads));
    options.min_snr = a.min_snr;
    options.max_speed_mps = a.max_speed_mps;
    options.threads = a.threads;
    options.align = a.align;
    options.denoise = a.denoise;

    // Refuse an output the result writer would refuse, before the work (the
    // writer checks again, and writes the folder whole or not at all).
    {
        namespace fs = std::filesystem;
        std::error_code ec;
        const fs::path target(a.out);
        if (fs::exists(target, ec)) {
            if (!fs::is_directory(target, ec))
                throw io_error(a.out + ": exists and is not a folder; not replacing it");
            if (!fs::is_empty(target, ec) && !fs::exists(target / io::result_file, ec))
                throw io_error(a.out + ": refusing to replace it: not a result folder (it has no " +
                               std::string(io::result_file) + ")");
        }
    }

    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    nlohmann::json extra = nlohmann::json::object();
    const capture cap = io::read_capture(a.capture, &extra);
    const auto truth = io::read_capture_truth(a.capture);
    const auto t1 = clock::now();

    progress_meter meter(err, "reconstruct: estimating");
    options.progress = [&](double f) { meter(f); };
    const reconstruction r = reconstruct(cap, extra, options);
    meter.finish();

    std::optional<truth_comparison> comparison;
    if (truth) comparison = compare(r, *truth);
    nlohmann::json info = describe(r, options, comparison);
    std::optional<truth_comparison> before_denoising;
    if (truth && r.denoising.applied) {
        before_denoising = compare_before_denoising(r, *truth);
        info["errors_before_denoise"] = {{"velocity_mps",
                                          {{"median_abs", before_denoising->velocity.median_abs},
                                           {"rmse", before_denoising->velocity.rmse},
                                           {"p95_abs", before_denoising->velocity.p95_abs}}}};
    }
    info["capture"] = a.capture;
    info["timings_s"]["read"] = std::chrono::duration<double>(t1 - t0).count();

    io::result_maps maps;
    maps.width = r.width;
    maps.height = r.height;
    maps.velocity_mps = r.velocity_mps;
    maps.depth_m = r.depth_m;
    maps.amplitude = r.amplitude;
    io::result_images images;
    images.amplitude_unit = "e-/s";
    const auto t2 = clock::now();
    io::write_result(a.out, maps, info, images);
    const double write_s = std::chrono::duration<double>(clock::now() - t2).count();

    if (!a.quiet) {
        out << "capture " << a.capture << ": " << cap.meta.width << " x " << cap.meta.height
            << ", layout " << cap.meta.layout << ", " << cap.meta.subframes.size()
            << " subframes\n";
        out << "estimator: " << to_string(r.used) << " (" << r.choice << ")\n";
        for (const auto& w : r.warnings)
            out << "warning: " << w << '\n';
        if (r.alignment.applied) {
            const bool any = std::any_of(r.alignment.subframes.begin(), r.alignment.subframes.end(),
                                         [](const auto& e) { return e.warped; });
            out << "aligned onto subframe " << r.alignment.reference
                << (any ? ":\n" : ": every subframe used was exposed with it, nothing to warp\n");
            for (const auto& e : r.alignment.subframes)
                if (e.warped) {
                    char buf[160];
                    std::snprintf(buf, sizeof buf,
                                  "  subframe %d: mean %.2f px, max %.1f px, %zu pixels without "
                                  "a source\n",
                                  e.subframe, e.mean_displacement_px, e.max_displacement_px,
                                  e.dropped);
                    out << buf;
                }
        }
        if (r.denoising.applied) {
            char buf[160];
            std::snprintf(buf, sizeof buf,
                          "denoised the velocity: noise %.3g m/s at the median amplitude\n",
                          r.denoising.noise_sigma_mps);
            out << buf;
        }
        out << "valid pixels: " << r.valid() << " of " << r.velocity_mps.size();
        std::string sep = "; invalid: ";
        for (int k = 1; k < pixel_reason_count; ++k)
            if (r.counts[static_cast<std::size_t>(k)] > 0) {
                out << sep << to_string(static_cast<pixel_reason>(k)) << ' '
                    << r.counts[static_cast<std::size_t>(k)];
                sep = ", ";
            }
        out << '\n';
        if (before_denoising) {
            char buf[160];
            std::snprintf(buf, sizeof buf,
                          "velocity before denoising: median |e| %.4g, RMSE %.4g, p95 |e| %.4g "
                          "m/s\n",
                          before_denoising->velocity.median_abs, before_denoising->velocity.rmse,
                          before_denoising->velocity.p95_abs);
            out << buf;
        }
        if (comparison) out << format_comparison(*comparison);
        char buf[128];
        std::snprintf(buf, sizeof buf, " (estimate %.2f s, write %.2f s)\n", r.seconds, write_s);
        out << "wrote " << a.out << buf;
    }
    return 0;
}

} // namespace dtof::tool
