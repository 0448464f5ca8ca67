#pragma once
// The noise of each demultiplexed measurement A - B (docs/pipeline.md, "Noise").
//
// A two-bucket pixel reports D = A - B; its variance is the shot noise of
// both buckets plus twice the read and quantisation noise of one:
//     var(D) = (A + B) + 2 read^2 + 2 step^2 / 12          [electrons^2]
// The capture says how much of this it knows:
//  - "noise_free": true: the planes are exact, var = 0;
//  - intensity planes (A + B): var per sample from them, plus the read and
//    ADC terms of "read_noise_e" / "adc_step_e" where given;
//  - neither (what most cameras deliver): the variance is estimated from the
//    data, as a Poisson-Gaussian model var = gain * P + floor in a per-pixel
//    signal level P (the homodyne magnitude), fitted to local residuals
//    (below). Nothing reads keys outside the capture format.
//
// The estimate from the data: every raw sample of every subframe is compared
// with the mean of its four nearest samples of the same subframe (the four
// edge neighbours, or the four diagonal ones where the layout interleaves, as
// a checkerboard does, or the four two pixels away along the axes, where the
// subframe's lattice has spacing 2, as a 2x2 mosaic's): for a smooth scene e = x - mean(neighbours)
// has variance 1.25 var. The samples are sorted into bins of equal count by the signal level P at
// the pixel they see, each bin's variance is taken robustly from the smallest 90 % of e^2 (edges
// and texture are outliers, not noise), and var = gain * P + floor is fitted to the bins by
// weighted least squares (bins far above the line, textured surfaces, set aside and the line fitted
// again), with the floor no lower than the read and ADC noise the capture documents. P = sqrt(2
// mean_j D_j^2) over the homodyne subframes (psi = 0 and pi/2 give hypot(m0, m90)), corrected once
// for its own noise bias.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "../core/capture.hpp"
#include "../layout/any_layout.hpp"

namespace dtof {

/// Where a reconstruction's noise model came from.
enum class noise_source {
    exact,     ///< the capture says "noise_free": true
    intensity, ///< shot noise from the A + B planes
    estimated, ///< fitted to the data (no intensity planes)
    unknown,   ///< no intensity and too few usable samples to estimate it
};

constexpr const char* to_string(noise_source s) {
    switch (s) {
    case noise_source::exact:
        return "exact";
    case noise_source::intensity:
        return "intensity";
    case noise_source::estimated:
        return "estimated";
    case noise_source::unknown:
        return "unknown";
    }
    return "unknown";
}

/// var(D) = shot_gain * level + floor_e2 for the estimated model; for the
/// intensity model level is A + B and shot_gain 1.
struct noise_model {
    noise_source source = noise_source::unknown;
    double shot_gain = 0.0; ///< [electrons^2 per unit of level]
    double floor_e2 = 0.0;  ///< [electrons^2]
    /// Of the estimate: samples used, bins fitted, bins set aside as textured (far
    /// above the line), and the largest relative misfit of a fitted bin.
    std::size_t samples = 0;
    int bins = 0;
    int textured_bins = 0;
    double worst_bin_misfit = 0.0;
    std::string method;
    double variance(double level) const { return shot_gain * std::max(level, 0.0) + floor_e2; }
};

/// The floor 2 read^2 + 2 step^2 / 12 from what the capture documents (0 for
/// what it does not say; a uint16 capture's step is its gain).
inline double documented_floor_e2(const capture_meta& m) {
    const double read = m.read_noise_e.value_or(0.0);
    const double step = m.adc_step_e.value_or(m.gain_e_per_dn.value_or(0.0));
    return 2.0 * read * read + 2.0 * step * step / 12.0;
}

/// The signal level P per pixel (sensor-0 grid): sqrt(2 mean D^2) over the
/// homodyne subframes valid there (all subframes if none is homodyne); NaN
/// where none is valid. `values[j]` / `valid[j]` are demultiplexed subframe j
/// (empty for subframes not demultiplexed).
/// Whether the homodyne subframes' phases balance, |sum_j exp(2 i psi_j)| below a
/// tenth of their count (psi = 0 and pi/2, or four phases): only then is
/// sqrt(2 mean D^2) the magnitude at every depth, a proxy of the pixel's light.
inline bool homodyne_phases_balance(const capture_meta& m) {
    double c = 0, s = 0;
    int n = 0;
    for (const auto& sf : m.subframes)
        if (std::fabs(sf.sensor_frequency_hz - m.illumination_hz) <= 1e-9 * m.illumination_hz) {
            c += std::cos(2 * sf.phase_rad);
            s += std::sin(2 * sf.phase_rad);
            ++n;
        }
    return n >= 2 && std::hypot(c, s) < 0.1 * n;
}

inline std::vector<float> signal_level(const capture_meta& m,
                                       const std::vector<std::vector<float>>& values,
                                       const std::vector<std::vector<std::uint8_t>>& valid) {
    const std::size_t n = static_cast<std::size_t>(m.width) * static_cast<std::size_t>(m.height);
    std::vector<int> homodyne;
    for (std::size_t j = 0; j < m.subframes.size(); ++j)
        if (j < values.size() && !values[j].empty() &&
            std::fabs(m.subframes[j].sensor_frequency_hz - m.illumination_hz) <=
                1e-9 * m.illumination_hz)
            homodyne.push_back(static_cast<int>(j));
    if (homodyne.empty())
        for (std::size_t j = 0; j < values.size(); ++j)
            if (!values[j].empty()) homodyne.push_back(static_cast<int>(j));
    std::vector<float> level(n, std::numeric_limits<float>::quiet_NaN());
    for (std::size_t i = 0; i < n; ++i) {
        double sum = 0.0;
        int count = 0;
        for (int j : homodyne) {
            const auto u = static_cast<std::size_t>(j);
            if (!valid[u][i]) continue;
            sum += static_cast<double>(values[u][i]) * values[u][i];
            ++count;
        }
        if (count > 0) level[i] = static_cast<float>(std::sqrt(2.0 * sum / count));
    }
    return level;
}

namespace detail {

struct residual_sample {
    double level;
    double e2;
};

/// e^2 of every raw sample of `subframe` against its four same-subframe
/// neighbours, with the level at the pixel it sees.
inline void collect_residuals(const any_layout& layout, const capture_meta& m,
                              const raw_planes& raw, int subframe, const std::vector<float>& level,
                              std::vector<residual_sample>& out) {
    const auto& s = m.subframes[static_cast<std::size_t>(subframe)];
    const int w = raw.width, h = raw.height, p = s.plane;
    const float* plane = raw.plane(p);
    auto carries = [&](int x, int y) {
        return x >= 0 && y >= 0 && x < w && y < h && layout.subframe_at(m, p, x, y) == subframe;
    };
    static constexpr int edge[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
    static constexpr int diagonal[4][2] = {{-1, -1}, {1, 1}, {1, -1}, {-1, 1}};
    // the next ring: a layout whose subframe lattice has spacing 2 (a 2x2 mosaic)
    static constexpr int second[4][2] = {{-2, 0}, {2, 0}, {0, -2}, {0, 2}};
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            if (!carries(x, y)) continue;
            const int(*nb)[2] = nullptr;
            if (carries(x - 1, y) && carries(x + 1, y) && carries(x, y - 1) && carries(x, y + 1))
                nb = edge;
            else if (carries(x - 1, y - 1) && carries(x + 1, y + 1) && carries(x + 1, y - 1) &&
                     carries(x - 1, y + 1))
                nb = diagonal;
            else if (carries(x - 2, y) && carries(x + 2, y) && carries(x, y - 2) &&
                     carries(x, y + 2))
                nb = second;
            if (!nb) continue;
            const double c = plane[static_cast<std::size_t>(y) * w + x];
            double mean = 0.0;
            for (int k = 0; k < 4; ++k)
                mean += plane[static_cast<std::size_t>(y + nb[k][1]) * w + x + nb[k][0]];
            mean *= 0.25;
            const double e = c - mean;
            if (!std::isfinite(e)) continue;
            const auto pos = layout.scene_position(m, subframe, x, y);
            const long px = std::lround(pos[0]), py = std::lround(pos[1]);
            if (px < 0 || py < 0 || px >= m.width || py >= m.height) continue;
            const float l = level[static_cast<std::size_t>(py) * m.width + px];
            if (!std::isfinite(l)) continue;
            out.push_back({l, e * e});
        }
}

/// Weighted least squares of var = a level + b over bins, a >= 0, b >= min_b (the
/// floor the capture documents: read and ADC noise are there whatever the data say).
inline void fit_line(const std::vector<double>& x, std::vector<double> v,
                     const std::vector<double>& weight, double min_b, double& a, double& b) {
    for (double& y : v)
        y -= min_b;
    auto solve = [&](bool with_slope, bool with_offset) {
        double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
        for (std::size_t k = 0; k < x.size(); ++k) {
            sw += weight[k];
            sx += weight[k] * x[k];
            sy += weight[k] * v[k];
            sxx += weight[k] * x[k] * x[k];
            sxy += weight[k] * x[k] * v[k];
        }
        if (with_slope && with_offset) {
            const double det = sw * sxx - sx * sx;
            a = det > 0 ? (sw * sxy - sx * sy) / det : 0.0;
            b = det > 0 ? (sy - a * sx) / sw : sy / sw;
        } else if (with_slope) {
            a = sxx > 0 ? sxy / sxx : 0.0;
            b = 0.0;
        } else {
            a = 0.0;
            b = sy / sw;
        }
    };
    solve(true, true);
    if (b < 0) solve(true, false);
    if (a < 0) solve(false, true);
    b = std::max(b, 0.0) + min_b;
}

} // namespace detail

/// Fits var(D) = shot_gain * P + floor to the data (see the top of this file).
/// `level` is signal_level() of the capture. Returns source unknown when fewer
/// than `min_samples` samples are usable.
inline noise_model estimate_noise(const any_layout& layout, const capture_meta& m,
                                  const raw_planes& raw, const std::vector<int>& subframes,
                                  const std::vector<float>& level, std::size_t min_samples = 400) {
    noise_model model;
    model.method = "local residuals against the four nearest same-subframe samples, binned by "
                   "the homodyne magnitude, variance per bin from the smallest 90 % of squared "
                   "residuals, weighted fit of "
                   "var = gain * magnitude + floor";
    std::vector<detail::residual_sample> samples;
    for (int j : subframes)
        detail::collect_residuals(layout, m, raw, j, level, samples);
    model.samples = samples.size();
    if (samples.size() < min_samples) return model;
    std::sort(samples.begin(), samples.end(),
              [](const auto& a, const auto& b) { return a.level < b.level; });
    const int bins = static_cast<int>(std::clamp<std::size_t>(samples.size() / 2000, 4, 32));
    // A variance from the mean of the smallest 90 % of e^2 (edges and texture are the
    // largest; a median would fail on quantised data, where many e are exactly 0): for a
    // Gaussian that mean is P(chi2_3 < q) / 0.9 = 0.623015 var(e), q the 90 % point of
    // chi2_1; e = x - mean of 4 has var(e) = 1.25 var(x).
    constexpr double kept = 0.9;
    constexpr double trimmed_chi2_1 = 0.623015;
    std::vector<double> x, v, weight;
    std::vector<double> e2;
    for (int b = 0; b < bins; ++b) {
        const std::size_t lo = samples.size() * static_cast<std::size_t>(b) / bins;
        const std::size_t hi = samples.size() * static_cast<std::size_t>(b + 1) / bins;
        e2.clear();
        double mean_level = 0.0;
        for (std::size_t k = lo; k < hi; ++k) {
            e2.push_back(samples[k].e2);
            mean_level += samples[k].level;
        }
        const std::size_t count = hi - lo;
        if (count < 16) continue;
        mean_level /= static_cast<double>(count);
        const std::size_t keep = static_cast<std::size_t>(kept * static_cast<double>(count));
        std::nth_element(e2.begin(), e2.begin() + static_cast<std::ptrdiff_t>(keep), e2.end());
        double trimmed = 0.0;
        for (std::size_t k = 0; k < keep; ++k)
            trimmed += e2[k];
        const double var = trimmed / static_cast<double>(keep) / trimmed_chi2_1 / 1.25;
        x.push_back(mean_level);
        v.push_back(var);
        // the relative error of a variance from n samples is ~ sqrt(2 / n) (times ~1.3 for
        // the median): weight by count / var^2
        weight.push_back(var > 0 ? static_cast<double>(count) / (var * var) : 0.0);
    }
    if (x.size() < 2) return model;
    double a = 0, b = 0;
    const double floor = documented_floor_e2(m);
    detail::fit_line(x, v, weight, floor, a, b);
    // Texture and edges only add to a bin's variance: a bin far above the line (a
    // textured surface, where most samples sit near an edge) is set aside and the
    // line fitted again to the rest.
    std::vector<double> xs, vs, ws;
    for (std::size_t k = 0; k < x.size(); ++k)
        if (v[k] <= 1.5 * (a * x[k] + b)) {
            xs.push_back(x[k]);
            vs.push_back(v[k]);
            ws.push_back(weight[k]);
        }
    if (xs.size() >= 2 && xs.size() < x.size()) detail::fit_line(xs, vs, ws, floor, a, b);
    if (!(a >= 0) || !(b >= 0) || !(a > 0 || b > 0)) return model;
    model.source = noise_source::estimated;
    model.shot_gain = a;
    model.floor_e2 = b;
    const bool refitted = xs.size() >= 2;
    const auto& fx = refitted ? xs : x;
    const auto& fv = refitted ? vs : v;
    model.bins = static_cast<int>(fx.size());
    model.textured_bins = static_cast<int>(x.size()) - model.bins;
    for (std::size_t k = 0; k < fx.size(); ++k) {
        const double fit = a * fx[k] + b;
        model.worst_bin_misfit =
            std::max(model.worst_bin_misfit, std::fabs(fv[k] - fit) / std::max(fit, fv[k]));
    }
    return model;
}

} // namespace dtof
