#pragma once
// Is the velocity map noise-limited? A raw D-ToF pixel's sigma is tens of m/s
// at ordinary light levels (model.md, "The physical limit"), so a map of a
// fan turning at a few m/s can be pure noise while looking like data. The
// check compares the median predicted sigma with the speeds present, which
// must be estimated from the same noisy map: for an unbiased estimate with
// predicted variance sigma^2, E[v_est^2] = v^2 + sigma^2, so
// mean(v_est^2 - sigma^2) estimates the mean true v^2 (its own noise is
// ~sqrt(2 / n) sigma^2 over n pixels, so speeds below (2 / n)^(1/4) sigma
// are not resolved and read as ~0). Pixels rejected as out_of_range are not
// in the set, which biases the estimate low when sigma approaches max_speed.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include "reconstruction.hpp"

namespace dtof {

/// The check over the valid pixels of `r` with a finite, positive sigma:
/// the denoised map when its sigma describes it, else the raw estimate.
inline velocity_noise_report assess_velocity_noise(const reconstruction& r) {
    velocity_noise_report out;
    const bool denoised = r.denoising.applied && r.sigma_describes_denoised;
    const image_buffer<float>& v = r.denoising.applied && !denoised && !r.raw_velocity_mps.empty()
                                       ? r.raw_velocity_mps
                                       : r.velocity_mps;
    out.of_denoised = denoised;
    if (r.velocity_sigma_mps.empty() || v.empty()) return out;
    std::vector<float> sigmas;
    double excess = 0.0;
    for (int y = 0; y < r.height(); ++y)
        for (int x = 0; x < r.width(); ++x) {
            if (r.reason(x, y) != pixel_reason::ok) continue;
            const double s = r.velocity_sigma_mps(x, y), e = v(x, y);
            if (!(s > 0) || !std::isfinite(s) || !std::isfinite(e)) continue;
            sigmas.push_back(static_cast<float>(s));
            excess += e * e - s * s;
        }
    out.pixels = sigmas.size();
    if (sigmas.empty()) return out;
    const std::size_t mid = sigmas.size() / 2;
    std::nth_element(sigmas.begin(), sigmas.begin() + static_cast<std::ptrdiff_t>(mid),
                     sigmas.end());
    double median = sigmas[mid];
    if (sigmas.size() % 2 == 0)
        median =
            0.5 * (median + *std::max_element(sigmas.begin(),
                                              sigmas.begin() + static_cast<std::ptrdiff_t>(mid)));
    out.median_sigma_mps = median;
    out.speed_rms_mps = std::sqrt(std::max(0.0, excess / static_cast<double>(sigmas.size())));
    out.resolution_mps =
        std::pow(2.0 / static_cast<double>(sigmas.size()), 0.25) * out.median_sigma_mps;
    out.noise_limited = out.median_sigma_mps > out.speed_rms_mps;
    return out;
}

/// "RMS 3.2 m/s" or "below the noise's resolution of 13 m/s".
inline std::string speeds_present(const velocity_noise_report& n) {
    char buf[128];
    if (n.speed_rms_mps < n.resolution_mps)
        std::snprintf(buf, sizeof buf, "below the noise's resolution of %.2g m/s",
                      n.resolution_mps);
    else
        std::snprintf(buf, sizeof buf, "RMS %.3g m/s", n.speed_rms_mps);
    return buf;
}

/// "velocity over the N valid pixels: median sigma S m/s, speeds present
/// ..." (and ": noise-limited"), "(raw)" when it describes the raw map of a
/// denoised reconstruction; empty when no pixel has a sigma.
inline std::string velocity_noise_line(const velocity_noise_report& n, bool denoised) {
    if (n.pixels == 0) return {};
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "velocity%s over the %zu valid pixels: median sigma %.3g m/s, speeds present "
                  "%s%s",
                  denoised && !n.of_denoised ? " (raw)" : "", n.pixels, n.median_sigma_mps,
                  speeds_present(n).c_str(), n.noise_limited ? ": noise-limited" : "");
    return buf;
}

/// The warning reconstruct adds when the map is noise-limited.
inline std::string noise_limited_warning(const velocity_noise_report& n) {
    char buf[640];
    std::snprintf(buf, sizeof buf,
                  "noise-limited velocity%s: the median predicted sigma, %.3g m/s, exceeds the "
                  "speeds present (%s; sqrt(mean(v^2 - sigma^2))), both over the %zu valid "
                  "pixels; more light, a longer exposure, a higher frequency, denoising or "
                  "averaging frames bring sigma down",
                  n.of_denoised ? " (denoised)" : "", n.median_sigma_mps, speeds_present(n).c_str(),
                  n.pixels);
    return buf;
}

} // namespace dtof
