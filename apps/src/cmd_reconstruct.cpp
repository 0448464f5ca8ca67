// dtof reconstruct: a capture folder to a result folder, through the
// library's pipeline (dtof/pipeline): parse, read, call, write, print. A
// sequence folder (sequence.json) becomes one result folder per frame and an
// animation of the velocity (dtof/io/sequence_result.hpp).
#include <cmath>
#include <cstdio>
#include <exception>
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

/// "M" (symmetric, when allowed) or "LO,HI", finite with LO < HI.
io::display_range parse_range(const std::string& flag, const std::string& text, bool symmetric) {
    const auto number = [&](const std::string& t) {
        std::size_t used = 0;
        double v = 0;
        try {
            v = std::stod(t, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != t.size() || !std::isfinite(v))
            throw usage_error(flag + ": '" + t + "' is not a number");
        return v;
    };
    const auto comma = text.find(',');
    io::display_range r;
    if (comma == std::string::npos) {
        if (!symmetric) throw usage_error(flag + " takes LO,HI, got '" + text + "'");
        const double m = number(text);
        if (!(m > 0)) throw usage_error(flag + " M must be > 0, got '" + text + "'");
        r = {-m, m};
    } else {
        r = {number(text.substr(0, comma)), number(text.substr(comma + 1))};
    }
    if (!(r.lo < r.hi)) throw usage_error(flag + ": LO must be below HI, got '" + text + "'");
    return r;
}

int reconstruct_sequence_folder(const reconstruct_args& a, reconstruct_options options,
                                const std::optional<io::calibration_use>& cal_use,
                                std::ostream& out, std::ostream& err) {
    io::sequence_result_options written;
    if (!a.velocity_range.empty())
        written.velocity_range = parse_range("--velocity-range", a.velocity_range, true);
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
            const auto& c = *comparisons[i];
            // "-" where a number is absent (the sigma maps describe the raw map)
            std::snprintf(
                buf, sizeof buf,
                "  steady pixels: velocity median |e| %.4g m/s (median sigma %s), "
                "depth median |e| %.4g m (median sigma %s)",
                c.velocity.median_abs, detail::report_number(c.velocity.median_sigma, 0).c_str(),
                c.depth.median_abs, detail::report_number(c.depth.median_sigma, 0).c_str());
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
    if (!a.denoiser.empty() && !a.denoise)
        throw usage_error("--denoiser chooses the denoiser of --denoise, which is not given");
    options.denoiser = a.denoiser == "pooled" ? denoise_method::pooled
                       : a.denoiser == "nlm"  ? denoise_method::binning_nlm
                                              : denoise_method::automatic;
    options.reference_fit = a.reference_fit;
    io::result_images images;
    if (!a.velocity_range.empty())
        images.velocity_range = parse_range("--velocity-range", a.velocity_range, true);
    if (!a.depth_range.empty())
        images.depth_range = parse_range("--depth-range", a.depth_range, false);
    // Refuse an output the result writer would refuse, before the work (the
    // writer checks again, and writes the folder whole or not at all).
    const bool sequence = io::is_sequence(a.capture);
    if (!a.depth_range.empty() && sequence)
        throw usage_error("--depth-range: for a single capture (a sequence's animation shows "
                          "the velocity)");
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
    io::write_reconstruction(a.out, r, info, images);

    if (!a.quiet) {
        out << format_report(cap.meta, r, comparison ? &*comparison : nullptr,
                             before ? &*before : nullptr);
        char buf[128];
        std::snprintf(buf, sizeof buf, "wrote %s (reconstruction %.2f s)\n", a.out.c_str(),
                      r.seconds.total);
        out << buf;
    }
    return 0;
}

} // namespace dtof::tool
