// dtof reconstruct: a capture folder to a result folder, through the
// library's pipeline (dtof/pipeline): parse, read, call, write, print. A
// sequence folder (sequence.json) becomes one result folder per frame and an
// animation of the velocity (dtof/io/sequence_result.hpp).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dtof/io/calibration.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/io/reconstruction.hpp"
#include "dtof/io/sequence.hpp"
#include "dtof/io/sequence_result.hpp"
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

/// "LO,HI" [m/s] with LO < HI, finite.
io::display_range parse_velocity_range(const std::string& text) {
    const auto comma = text.find(',');
    char* e1 = nullptr;
    char* e2 = nullptr;
    const std::string lo_text = text.substr(0, comma);
    const std::string hi_text = comma == std::string::npos ? "" : text.substr(comma + 1);
    const double lo = std::strtod(lo_text.c_str(), &e1), hi = std::strtod(hi_text.c_str(), &e2);
    if (comma == std::string::npos || lo_text.empty() || hi_text.empty() || *e1 || *e2 ||
        !std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
        throw usage_error("--velocity-range " + text +
                          ": expected LO,HI in m/s with LO < HI, e.g. -2,2");
    return {lo, hi};
}

int reconstruct_sequence_folder(const reconstruct_args& a, reconstruct_options options,
                                const std::optional<io::calibration_use>& cal_use,
                                std::ostream& out, std::ostream& err) {
    io::sequence_result_options written;
    if (!a.velocity_range.empty()) written.velocity_range = parse_velocity_range(a.velocity_range);
    io::check_writable_folder(a.out, {true, io::sequence_result_file, "sequence result"});
    const io::sequence_info seq = io::read_sequence_info(a.capture);
    std::vector<double> starts;
    for (const auto& f : seq.frames)
        starts.push_back(f.start_s);
    std::optional<progress_meter> meter;
    if (!a.quiet) {
        meter.emplace(err, "reconstruct: estimating " + std::to_string(seq.size()) + " frames");
        options.progress = [&](double f) { (*meter)(f); };
    }
    const sequence_reconstruction r = reconstruct_sequence(
        seq.size(), [&](std::size_t i) { return io::read_sequence_frame(a.capture, seq, i); },
        starts, seq.frames_per_second, options);
    if (meter) meter->finish();

    std::vector<std::optional<truth_comparison>> comparisons(r.size());
    for (std::size_t i = 0; i < r.size(); ++i)
        if (const auto truth =
                io::read_capture_truth(std::filesystem::path(a.capture) / seq.frames[i].folder))
            comparisons[i] = compare(r.frames[i], io::truth_of(*truth));
    const io::display_range range = io::write_sequence_reconstruction(
        a.out, r,
        [&](std::size_t i) {
            nlohmann::json info = io::describe(r.frames[i], options, comparisons[i], cal_use);
            info["capture"] = (std::filesystem::path(a.capture) / seq.frames[i].folder).string();
            info["sequence_frame"] = {{"index", i}, {"start_s", r.start_s[i]}};
            return info;
        },
        written);
    if (a.quiet) return 0;
    const auto& first = r.frames.front();
    out << "sequence: " << r.size() << " frames at " << r.frames_per_second << " fps, "
        << first.width() << " x " << first.height() << '\n';
    char buf[256];
    for (std::size_t i = 0; i < r.size(); ++i) {
        std::snprintf(buf, sizeof buf, "  %s  t = %-9.6g s  %-10s  valid %zu of %zu",
                      io::frame_folder_name(i, r.size()).c_str(), r.start_s[i],
                      to_string(r.frames[i].used).c_str(), r.frames[i].valid(),
                      r.frames[i].pixels());
        out << buf;
        if (comparisons[i]) {
            std::snprintf(buf, sizeof buf,
                          "  velocity median |e| %.4g m/s, depth median |e| %.4g m",
                          comparisons[i]->velocity.median_abs, comparisons[i]->depth.median_abs);
            out << buf;
        }
        out << '\n';
    }
    double total = 0;
    for (const auto& f : r.frames)
        total += f.seconds.total;
    std::snprintf(buf, sizeof buf,
                  "wrote %s: %zu result folders and %s (animated PNG, velocity %.4g to %.4g m/s) "
                  "(reconstruction %.2f s)\n",
                  a.out.c_str(), r.size(), io::velocity_animation_file, range.lo, range.hi, total);
    out << buf;
    return 0;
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
    options.reference_fit = a.reference_fit;
    const bool sequence = io::is_sequence(a.capture);
    if (!a.velocity_range.empty() && !sequence)
        throw usage_error("--velocity-range: for a sequence folder (one with sequence.json)");
    // Refuse an output the result writer would refuse, before the work (the
    // writer checks again, and writes the folder whole or not at all).
    if (!sequence) io::check_writable_folder(a.out, {true, io::result_file, "result"});

    // The calibration first: a missing or broken one fails before the work.
    std::optional<calibration> cal;
    std::optional<io::calibration_use> cal_use;
    if (!a.calibration.empty()) {
        cal = io::read_calibration(a.calibration);
        cal_use = io::calibration_use{a.calibration, cal->method, cal->created_utc};
    }
    if (cal) options.calibration = &*cal;
    if (sequence) return reconstruct_sequence_folder(a, options, cal_use, out, err);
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
