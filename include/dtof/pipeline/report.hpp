#pragma once
// The plain-text report of a reconstruction, as `dtof reconstruct` prints it:
// what was estimated and how, the pixel counts, and, with a truth, the errors
// over the steady and the unsteady pixels apart, each row with the sigma the
// estimator predicted over the same pixels. Every number names the pixels it
// is taken over.
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "../core/capture.hpp"
#include "compare.hpp"
#include "noise_limit.hpp"
#include "reconstruction.hpp"

namespace dtof {

namespace detail {

inline std::string report_number(double v, int width) {
    char buf[64];
    if (std::isfinite(v))
        std::snprintf(buf, sizeof buf, "%*.4g", width, v + 0.0); // + 0.0: no "-0"
    else
        std::snprintf(buf, sizeof buf, "%*s", width, "-");
    return buf;
}

inline std::string report_row(const char* name, const error_stats& s) {
    char head[64];
    std::snprintf(head, sizeof head, "    %-20s", name);
    return head + report_number(s.median_abs, 12) + report_number(s.rmse, 12) +
           report_number(s.p95_abs, 12) + report_number(s.median_sigma, 13) +
           report_number(s.z_std, 9) + "\n";
}

inline std::string report_set(const char* label, const pixel_set_errors& e,
                              const pixel_set_errors* before) {
    char buf[400];
    if (e.truth_pixels == 0) return std::string("  ") + label + ": none\n";
    std::snprintf(buf, sizeof buf, "  %s: %zu valid of %zu (%.1f %%)\n", label, e.valid_pixels,
                  e.truth_pixels, 100.0 * e.valid_fraction());
    std::string out = buf;
    if (e.valid_pixels == 0) return out;
    std::snprintf(buf, sizeof buf, "    %-20s%12s%12s%12s%13s%9s\n", "", "median |e|", "RMSE",
                  "p95 |e|", "median sigma", "std(z)");
    out += buf;
    if (before) out += report_row("velocity, raw", before->velocity);
    out += report_row(before ? "velocity, denoised" : "velocity [m/s]", e.velocity);
    out += report_row("depth [m]", e.depth);
    // What std(z) far from 1 means, said where it happens.
    std::vector<std::pair<const char*, const error_stats*>> judged{{"velocity", &e.velocity},
                                                                   {"depth", &e.depth}};
    if (before) judged.insert(judged.begin(), {"velocity", &before->velocity});
    for (const auto& [name, st] : judged) {
        if (!(st->count >= 30) || !std::isfinite(st->z_std)) continue;
        if (st->z_std < 0.3)
            out += std::string("    note: the ") + name +
                   " errors are far below the predicted sigma (std(z) " +
                   report_number(st->z_std, 0) +
                   "): the estimates are pinned to a value, not precise (readings quantised "
                   "to 0, or selected by the validity tests)\n";
        else if (st->z_std > 3.0)
            out += std::string("    note: the ") + name +
                   " errors exceed the predicted sigma (std(z) " + report_number(st->z_std, 0) +
                   "): something the model leaves out dominates (motion during the capture, "
                   "mixed pixels, calibration)\n";
    }
    return out;
}

} // namespace detail

/// The report of `r` (reconstructed from a capture described by `meta`);
/// with `truth`, the errors against it, and with `before` (the comparison of
/// the raw velocity, when denoised) both velocity rows.
inline std::string format_report(const capture_meta& meta, const reconstruction& r,
                                 const truth_comparison* truth = nullptr,
                                 const truth_comparison* before = nullptr) {
    std::string out;
    char buf[640];
    std::snprintf(buf, sizeof buf, "capture: %d x %d, layout %s, %zu subframes\n", meta.width,
                  meta.height, meta.layout.c_str(), meta.subframes.size());
    out += buf;
    out += "estimator: " + std::string(to_string(r.used)) + " (" + r.choice + ")\n";
    for (const auto& w : r.warnings)
        out += "warning: " + w + '\n';
    out += "noise: " + std::string(to_string(r.noise.source));
    if (r.noise.source == noise_source::estimated) {
        std::snprintf(buf, sizeof buf,
                      " from the data (no intensity planes): var = %.3g x magnitude + %.3g e^2, "
                      "%zu samples in %d bins (worst off the line by %.0f %%; %d textured bins "
                      "set aside)",
                      r.noise.shot_gain, r.noise.floor_e2, r.noise.samples, r.noise.bins,
                      100 * r.noise.worst_bin_misfit, r.noise.textured_bins);
        out += buf;
    } else if (r.noise.source == noise_source::intensity) {
        std::snprintf(buf, sizeof buf, " (A + B planes, floor %.3g e^2)", r.noise.floor_e2);
        out += buf;
    }
    out += '\n';
    for (const auto& n : r.calibration_applied)
        out += "calibration: " + n + '\n';
    for (const auto& n : r.not_applied)
        out += "not applied: " + n + '\n';
    if (r.alignment.applied) {
        bool any = false;
        for (const auto& e : r.alignment.subframes)
            any = any || e.warped;
        out += "aligned onto subframe " + std::to_string(r.alignment.reference) +
               (any ? ":\n" : ": every subframe used was exposed with it, nothing to warp\n");
        for (const auto& e : r.alignment.subframes)
            if (e.warped) {
                std::snprintf(buf, sizeof buf,
                              "  subframe %d: mean %.2f px, max %.1f px, %zu pixels without a "
                              "source\n",
                              e.subframe, e.mean_displacement_px, e.max_displacement_px, e.dropped);
                out += buf;
            }
    }
    if (r.denoising.applied) {
        std::snprintf(buf, sizeof buf,
                      "denoised %s: raw noise %.3g m/s at the median amplitude (the sigma maps "
                      "describe the %s)\n",
                      r.denoising.pooled ? "velocity and depth by pooling the measurements of "
                                           "similar pixels"
                                         : "the velocity by binning non-local means",
                      r.denoising.noise_sigma_mps,
                      r.sigma_describes_denoised ? "denoised estimate" : "raw estimate");
        out += buf;
    }
    out += "valid pixels: " + std::to_string(r.valid()) + " of " + std::to_string(r.pixels()) +
           " (all pixels)";
    std::string sep = "; invalid: ";
    for (int k = 1; k < pixel_reason_count; ++k)
        if (r.counts[static_cast<std::size_t>(k)] > 0) {
            out += sep + std::string(to_string(static_cast<pixel_reason>(k))) + ' ' +
                   std::to_string(r.counts[static_cast<std::size_t>(k)]);
            sep = ", ";
        }
    out += '\n';
    if (const auto line = velocity_noise_line(r.velocity_noise, r.denoising.applied); !line.empty())
        out += line + '\n';
    if (!truth) return out;
    out += "error against the truth (median sigma: the estimator's predicted 1-sigma over the "
           "same pixels; std(z): spread of error / sigma, 1 when sigma is right; -: none):\n";
    out += detail::report_set("steady pixels (one surface throughout the capture)", *truth, before);
    out += detail::report_set("unsteady pixels (an edge crosses them during the capture; the truth "
                              "is at the reference time)",
                              truth->unsteady, before ? &before->unsteady : nullptr);
    if (!truth->objects.empty()) {
        out += "  per object, over its steady pixels (velocity medians over the valid ones):\n";
        std::snprintf(buf, sizeof buf, "    %-14s%16s%14s%14s%12s%12s%13s\n", "", "valid / pixels",
                      "true v [m/s]", "estimated v", "median |e|", "RMSE", "median sigma");
        out += buf;
        for (const auto& o : truth->objects) {
            char head[96];
            std::snprintf(
                head, sizeof head, "    %-14s%16s", o.name.c_str(),
                (std::to_string(o.valid_pixels) + " / " + std::to_string(o.truth_pixels)).c_str());
            out += head + detail::report_number(o.truth_median_velocity_mps, 14) +
                   detail::report_number(o.estimate_median_velocity_mps, 14) +
                   detail::report_number(o.velocity.median_abs, 12) +
                   detail::report_number(o.velocity.rmse, 12) +
                   detail::report_number(o.velocity.median_sigma, 13) + "\n";
        }
    }
    if (before)
        out += r.sigma_describes_denoised
                   ? "  (the sigma maps describe the denoised values: the raw row has no sigma)\n"
                   : "  (the sigma maps describe the raw velocity: the denoised row has no "
                     "sigma)\n";
    return out;
}

} // namespace dtof
