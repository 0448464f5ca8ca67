// dtof reconstruct: a capture folder to a result folder, through the
// library's pipeline (dtof/pipeline): parse, read, call, write, print.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dtof/io/calibration.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/io/reconstruction.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "progress.hpp"

namespace dtof::tool {

namespace {

std::string format_stats_row(const char* name, const error_stats& s) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "  %-16s %12.4g %12.4g %12.4g %12.4g %8.3g\n", name,
                  s.median_abs, s.rmse, s.p95_abs, s.median_sigma, s.z_std);
    return buf;
}

void print_report(std::ostream& out, const capture& cap, const reconstruction& r,
                  const std::optional<truth_comparison>& c,
                  const std::optional<truth_comparison>& before) {
    out << "capture: " << cap.meta.width << " x " << cap.meta.height << ", layout "
        << cap.meta.layout << ", " << cap.meta.subframes.size() << " subframes\n";
    out << "estimator: " << to_string(r.used) << " (" << r.choice << ")\n";
    for (const auto& w : r.warnings)
        out << "warning: " << w << '\n';
    out << "noise: " << to_string(r.noise.source);
    char buf[256];
    if (r.noise.source == noise_source::estimated) {
        std::snprintf(buf, sizeof buf,
                      " from the data (no intensity planes): var = %.3g x magnitude + %.3g e^2, "
                      "%zu samples in %d bins (worst off the line by %.0f %%; %d textured bins "
                      "set aside)",
                      r.noise.shot_gain, r.noise.floor_e2, r.noise.samples, r.noise.bins,
                      100 * r.noise.worst_bin_misfit, r.noise.textured_bins);
        out << buf;
    } else if (r.noise.source == noise_source::intensity) {
        std::snprintf(buf, sizeof buf, " (A + B planes, floor %.3g e^2)", r.noise.floor_e2);
        out << buf;
    }
    out << '\n';
    for (const auto& n : r.calibration_applied)
        out << "calibration: " << n << '\n';
    for (const auto& n : r.not_applied)
        out << "not applied: " << n << '\n';
    if (r.alignment.applied) {
        bool any = false;
        for (const auto& e : r.alignment.subframes)
            any = any || e.warped;
        out << "aligned onto subframe " << r.alignment.reference
            << (any ? ":\n" : ": every subframe used was exposed with it, nothing to warp\n");
        for (const auto& e : r.alignment.subframes)
            if (e.warped) {
                std::snprintf(buf, sizeof buf,
                              "  subframe %d: mean %.2f px, max %.1f px, %zu pixels without a "
                              "source\n",
                              e.subframe, e.mean_displacement_px, e.max_displacement_px, e.dropped);
                out << buf;
            }
    }
    if (r.denoising.applied) {
        std::snprintf(buf, sizeof buf,
                      "denoised the velocity: noise %.3g m/s at the median amplitude (the sigma "
                      "maps describe the raw estimate)\n",
                      r.denoising.noise_sigma_mps);
        out << buf;
    }
    out << "valid pixels: " << r.valid() << " of " << r.pixels() << " (all pixels)";
    std::string sep = "; invalid: ";
    for (int k = 1; k < pixel_reason_count; ++k)
        if (r.counts[static_cast<std::size_t>(k)] > 0) {
            out << sep << to_string(static_cast<pixel_reason>(k)) << ' '
                << r.counts[static_cast<std::size_t>(k)];
            sep = ", ";
        }
    out << '\n';
    if (!c) return;
    std::snprintf(buf, sizeof buf,
                  "error against the truth, over the %zu valid pixels of the %zu with a surface "
                  "(%.1f %%):\n",
                  c->valid_pixels, c->truth_pixels, 100.0 * c->valid_fraction());
    out << buf;
    std::snprintf(buf, sizeof buf, "  %-16s %12s %12s %12s %12s %8s\n", "", "median |e|", "RMSE",
                  "p95 |e|", "median sigma", "std(z)");
    out << buf;
    if (before) out << format_stats_row("velocity, raw", before->velocity);
    out << format_stats_row(before ? "velocity, denoised" : "velocity [m/s]", c->velocity);
    out << format_stats_row("depth [m]", c->depth);
    out << "  (sigma: the estimator's predicted 1-sigma; std(z): spread of error / sigma, 1 when "
           "sigma is right)\n";
}

} // namespace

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
    if (!a.denoiser.empty() && !a.denoise)
        throw usage_error("--denoiser chooses the denoiser of --denoise, which is not given");
    options.denoiser = a.denoiser == "pooled" ? denoise_method::pooled
                       : a.denoiser == "nlm"  ? denoise_method::binning_nlm
                                              : denoise_method::automatic;
    options.reference_fit = a.reference_fit;
    // Refuse an output the result writer would refuse, before the work (the
    // writer checks again, and writes the folder whole or not at all).
    io::check_writable_folder(a.out, {true, io::result_file, "result"});

    // The calibration first: a missing or broken one fails before the work.
    std::optional<calibration> cal;
    std::optional<io::calibration_use> cal_use;
    if (!a.calibration.empty()) {
        cal = io::read_calibration(a.calibration);
        cal_use = io::calibration_use{a.calibration, cal->method, cal->created_utc};
    }
    const capture cap = io::read_capture(a.capture);
    const auto truth = io::read_capture_truth(a.capture);
    if (cal) options.calibration = &*cal;

    std::optional<progress_meter> meter;
    if (!a.quiet) {
        meter.emplace(err, "reconstruct: estimating");
        options.progress = [&](double f) { (*meter)(f); };
    }
    const reconstruction r = reconstruct(cap, options);
    if (meter) meter->finish();

    std::optional<truth_comparison> comparison, before;
    if (truth) {
        comparison = compare(r, io::truth_of(*truth));
        if (r.denoising.applied) before = compare(r, io::truth_of(*truth), &r.raw_velocity_mps);
    }
    nlohmann::json info = io::describe(r, options, comparison, cal_use);
    if (before) info["errors_before_denoise"] = io::describe(*before);
    info["capture"] = a.capture;
    io::write_reconstruction(a.out, r, info);

    if (!a.quiet) {
        print_report(out, cap, r, comparison, before);
        char buf[128];
        std::snprintf(buf, sizeof buf, "wrote %s (reconstruction %.2f s)\n", a.out.c_str(),
                      r.seconds.total);
        out << buf;
    }
    return 0;
}

} // namespace dtof::tool
