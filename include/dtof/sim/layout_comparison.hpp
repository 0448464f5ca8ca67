#pragma once
// Sensor layouts compared on one scene (docs/layouts.md, "Comparing designs"):
// the same scene, device, plan and timing rendered through each layout (by
// its registered name: make_meta arranges the subframes, the registry gives
// the policy), with noise, reconstructed by dtof::reconstruct, and measured
// against the truth. Everything is computed from the capture_meta each layout
// produced (the subframes' start_s, plane, sensor) and the reconstruction;
// no layout is special-cased by name.
//
// What is measured, per layout (the pixel sets are defined below):
//  - noise: velocity and depth RMSE over the "interior" pixels, with the
//    estimator's predicted 1-sigma (median, and std of error / sigma) and the
//    Cramer-Rao bound of each pixel's demultiplexed measurements (the median
//    of the per-pixel bounds over the same pixels);
//  - validity: the fraction of all pixels that are valid, and the count of
//    every reason code;
//  - ambiguity: the depth range c / (2 f_g), the velocity range (see
//    velocity_range_mps) and the fraction of the valid "steady" pixels whose
//    error is larger than half the alias period (a wrap);
//  - effective resolution: the 10-90 % width of the edge-spread function of
//    the velocity (and depth) map across the scene's edge, measured
//    perpendicular to it by the slanted-edge method (measure_edge_spread);
//  - motion artefacts: the error over the "swept" pixels (the layout's own,
//    and those swept in any layout compared) against the "steady" ones;
//  - capture time: first slot start to last slot end.
//
// Pixel sets (truth on the sensor-0 grid at meta.reference_time_s):
//  - surface: the rays of the pixel meet one surface at the reference time;
//  - steady:  they meet the same surface at the start of every exposure slot
//             (the truth the simulator writes);
//  - swept:   surface but not steady: an edge crosses the pixel between the
//             first and the last slot (errors against the reference-time truth);
//  - interior: steady, and at least interior_margin_px pixels (Chebyshev
//             distance) from every pixel that is not steady: no edge in the
//             neighbourhood a layout interpolates from.
// Errors are over the pixels of a set that the reconstruction marks ok.
//
// Needs the pipeline (dtof/pipeline) besides the simulator: link
// dtof::kernels_dispatch for the SIMD kernels, as for dtof::reconstruct.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "../core/capture.hpp"
#include "../core/constants.hpp"
#include "../core/error.hpp"
#include "../core/maps.hpp"
#include "../core/reason.hpp"
#include "../estimate/crlb.hpp"
#include "../estimate/phase.hpp"
#include "../layout/registry.hpp"
#include "../pipeline/compare.hpp"
#include "../pipeline/options.hpp"
#include "../pipeline/reconstruct.hpp"
#include "plans.hpp"
#include "render.hpp"
#include "scene.hpp"

namespace dtof::sim {

// ---- the edge-spread function ----------------------------------------------------------------

/// A near-vertical image line x = x0 + slope * y [pixels, pixel centres at
/// integers], found from a truth map.
struct image_line {
    double x0 = 0.0;
    double slope = 0.0; ///< dx / dy
    int first_row = 0;  ///< rows the line was found in
    int last_row = -1;
    std::size_t rows = 0;                                 ///< rows with one clean transition
    double angle_rad() const { return std::atan(slope); } ///< from vertical
    /// Signed distance of pixel (x, y) from the line, perpendicular to it
    /// [pixels], positive on the +x side.
    double distance(double x, double y) const {
        return (x - (x0 + slope * y)) / std::sqrt(1.0 + slope * slope);
    }
};

/// The edge of a two-level map (e.g. a truth depth map with a foreground
/// object): per row, the one place where the finite values change from one
/// side of the midway level to the other (midpoint of the two pixels, NaN
/// pixels between them skipped), fitted by least squares. nullopt when fewer
/// than `min_rows` rows show exactly one transition. The midway level is
/// halfway between the 5th and 95th percentiles of the finite values.
inline std::optional<image_line> find_vertical_edge(const image_buffer<float>& map,
                                                    std::size_t min_rows = 5) {
    std::vector<float> finite;
    for (float v : map.pixels)
        if (std::isfinite(v)) finite.push_back(v);
    if (finite.size() < 4) return std::nullopt;
    std::sort(finite.begin(), finite.end());
    const double lo = finite[finite.size() / 20],
                 hi = finite[finite.size() - 1 - finite.size() / 20];
    if (!(hi > lo)) return std::nullopt;
    const double mid = 0.5 * (lo + hi);
    std::vector<double> ys, xs;
    for (int y = 0; y < map.height; ++y) {
        int last = -1, transitions = 0;
        double at = 0.0;
        for (int x = 0; x < map.width; ++x) {
            const float v = map(x, y);
            if (!std::isfinite(v)) continue;
            if (last >= 0 && ((map(last, y) > mid) != (v > mid))) {
                ++transitions;
                at = 0.5 * (last + x);
            }
            last = x;
        }
        if (transitions == 1) {
            ys.push_back(y);
            xs.push_back(at);
        }
    }
    if (ys.size() < std::max<std::size_t>(min_rows, 2)) return std::nullopt;
    const double n = static_cast<double>(ys.size());
    const double my = std::accumulate(ys.begin(), ys.end(), 0.0) / n;
    const double mx = std::accumulate(xs.begin(), xs.end(), 0.0) / n;
    double syy = 0, sxy = 0;
    for (std::size_t i = 0; i < ys.size(); ++i) {
        syy += (ys[i] - my) * (ys[i] - my);
        sxy += (ys[i] - my) * (xs[i] - mx);
    }
    if (!(syy > 0)) return std::nullopt;
    image_line l;
    l.slope = sxy / syy;
    l.x0 = mx - l.slope * my;
    l.first_row = static_cast<int>(ys.front());
    l.last_row = static_cast<int>(ys.back());
    l.rows = ys.size();
    return l;
}

struct edge_spread_options {
    double bin_px = 0.25;       ///< width of the distance bins [pixels]
    double half_range_px = 8.0; ///< samples within this distance of the edge [pixels]
    double plateau_px = 4.0;    ///< the two levels: medians beyond this distance [pixels]
};

/// The edge-spread function of a map across a line, and its 10-90 % width.
struct edge_spread {
    bool measured = false;
    std::string why_not;                                        ///< when not measured
    double width_px = std::numeric_limits<double>::quiet_NaN(); ///< 10 % to 90 % [pixels]
    double low = std::numeric_limits<double>::quiet_NaN();      ///< level on the -distance side
    double high = std::numeric_limits<double>::quiet_NaN();     ///< level on the +distance side
    /// The pixels' noise: 1.4826 x the median absolute deviation of the two
    /// sides (beyond plateau_px) about their levels.
    double noise = std::numeric_limits<double>::quiet_NaN();
    std::size_t samples = 0;         ///< finite pixels within half_range_px
    std::vector<double> distance_px; ///< bin centres with samples
    std::vector<double> value;       ///< bin means (map units)
    std::vector<double> monotone;    ///< normalised 0 (low) to 1 (high), made monotone
};

/// Measures the edge-spread function of `map` across `edge` by the slanted-
/// edge method: every finite pixel of the rows the edge was found in, within
/// half_range_px of it, is binned by its perpendicular distance (a slanted
/// edge puts the pixels at every sub-pixel offset); the bin means are
/// normalised between the medians of the two sides beyond plateau_px, made
/// monotone non-decreasing by weighted isotonic regression (pool adjacent
/// violators; noise makes the raw means cross a level several times), and the
/// width is the distance between the 10 % and the 90 % crossings (linear
/// between bin centres). Not measured (why_not says why) when a bin's mean
/// is noisier than 10 % of the step: the pixels' noise (see `noise`) over
/// the square root of the median count of a bin. An ideal edge blurred by a Gaussian of standard
/// deviation s has width 2 x 1.2816 s.
inline edge_spread measure_edge_spread(const image_buffer<float>& map, const image_line& edge,
                                       const edge_spread_options& o = {}) {
    if (!(o.bin_px > 0) || !(o.half_range_px > o.plateau_px) || !(o.plateau_px > 0))
        throw domain_error("measure_edge_spread: need bin_px > 0 and half_range_px > "
                           "plateau_px > 0 [pixels]");
    edge_spread e;
    const int bins = static_cast<int>(std::ceil(2 * o.half_range_px / o.bin_px));
    std::vector<double> sum(static_cast<std::size_t>(bins), 0.0);
    std::vector<std::size_t> count(static_cast<std::size_t>(bins), 0);
    std::vector<double> left, right;
    for (int y = std::max(edge.first_row, 0); y <= std::min(edge.last_row, map.height - 1); ++y)
        for (int x = 0; x < map.width; ++x) {
            const float v = map(x, y);
            if (!std::isfinite(v)) continue;
            const double d = edge.distance(x, y);
            if (std::fabs(d) >= o.half_range_px) continue;
            ++e.samples;
            const int b = std::clamp(static_cast<int>(std::floor((d + o.half_range_px) / o.bin_px)),
                                     0, bins - 1);
            sum[static_cast<std::size_t>(b)] += v;
            ++count[static_cast<std::size_t>(b)];
            if (d <= -o.plateau_px) left.push_back(v);
            if (d >= o.plateau_px) right.push_back(v);
        }
    if (left.empty() || right.empty()) {
        char buf[120];
        std::snprintf(buf, sizeof buf, "no valid pixels beyond %.3g px on one side of the edge",
                      o.plateau_px);
        e.why_not = buf;
        return e;
    }
    auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        const std::size_t n = v.size();
        return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    };
    e.low = median(left);
    e.high = median(right);
    if (!(e.high != e.low)) {
        e.why_not = "the two sides of the edge have the same level";
        return e;
    }
    // the pixels' noise from the spread of the two sides about their levels
    std::vector<double> dev;
    for (double v : left)
        dev.push_back(std::fabs(v - e.low));
    for (double v : right)
        dev.push_back(std::fabs(v - e.high));
    e.noise = 1.4826 * median(dev);
    std::vector<double> w;
    for (int b = 0; b < bins; ++b) {
        const auto i = static_cast<std::size_t>(b);
        if (!count[i]) continue;
        e.distance_px.push_back(-o.half_range_px + (b + 0.5) * o.bin_px);
        e.value.push_back(sum[i] / static_cast<double>(count[i]));
        e.monotone.push_back((e.value.back() - e.low) / (e.high - e.low));
        w.push_back(static_cast<double>(count[i]));
    }
    const double typical = median(w);
    const double bin_noise = e.noise / std::sqrt(typical);
    if (!(bin_noise <= 0.1 * std::fabs(e.high - e.low))) {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "too noisy: a bin's mean has a noise of %.3g (%.3g per pixel, %.0f pixels "
                      "a bin), more than 10 %% of the step %.3g",
                      bin_noise, e.noise, typical, e.high - e.low);
        e.why_not = buf;
        return e;
    }
    // pool adjacent violators: blocks of (mean, weight, length)
    struct block {
        double mean, weight;
        std::size_t n;
    };
    std::vector<block> blocks;
    for (std::size_t i = 0; i < e.monotone.size(); ++i) {
        blocks.push_back({e.monotone[i], w[i], 1});
        while (blocks.size() > 1 && blocks[blocks.size() - 2].mean > blocks.back().mean) {
            const block b = blocks.back();
            blocks.pop_back();
            block& a = blocks.back();
            a.mean = (a.mean * a.weight + b.mean * b.weight) / (a.weight + b.weight);
            a.weight += b.weight;
            a.n += b.n;
        }
    }
    std::size_t k = 0;
    for (const auto& b : blocks)
        for (std::size_t j = 0; j < b.n; ++j)
            e.monotone[k++] = b.mean;
    auto crossing = [&](double level) -> double {
        for (std::size_t i = 0; i < e.monotone.size(); ++i) {
            if (e.monotone[i] < level) continue;
            if (i == 0) return std::numeric_limits<double>::quiet_NaN();
            const double f = (level - e.monotone[i - 1]) / (e.monotone[i] - e.monotone[i - 1]);
            return e.distance_px[i - 1] + f * (e.distance_px[i] - e.distance_px[i - 1]);
        }
        return std::numeric_limits<double>::quiet_NaN();
    };
    const double d10 = crossing(0.1), d90 = crossing(0.9);
    if (!std::isfinite(d10) || !std::isfinite(d90)) {
        char buf[120];
        std::snprintf(buf, sizeof buf,
                      "the edge-spread function does not cross 10 %% and 90 %% within %.3g px",
                      o.half_range_px);
        e.why_not = buf;
        return e;
    }
    e.width_px = d90 - d10;
    e.measured = true;
    return e;
}

// ---- the comparison --------------------------------------------------------------------------

/// The scene, device, plan and timing every layout captures, and how the
/// captures are rendered and reconstructed.
struct layout_comparison_request {
    scene sc;
    device dev;
    /// The plan, subframes, size, timing, harmonics, camera and registration;
    /// its `layout` is replaced by each name of `layouts`.
    meta_request capture;
    std::vector<std::string> layouts{"sequential", "checkerboard", "dual_sensor"};
    render_options render{}; ///< supersampling, seed; noise is always on
    reconstruct_options reconstruct{};
    int interior_margin_px = 2;
    edge_spread_options edge{};
};

/// Error statistics of one quantity over one pixel set.
struct set_errors {
    std::size_t pixels = 0; ///< in the set
    std::size_t valid = 0;  ///< of those, valid in the reconstruction (the statistics' pixels)
    double rmse = std::numeric_limits<double>::quiet_NaN();
    double median_abs = std::numeric_limits<double>::quiet_NaN();
    double median_sigma = std::numeric_limits<double>::quiet_NaN(); ///< estimator's 1-sigma
    double z_std = std::numeric_limits<double>::quiet_NaN();        ///< RMS of error / sigma
    /// Median of the per-pixel Cramer-Rao bounds (1-sigma); interior set only.
    double median_crlb = std::numeric_limits<double>::quiet_NaN();
};

struct quantity_report {
    set_errors interior, steady, swept;
    /// Over the pixels swept in any of the layouts compared (the same pixels
    /// for every layout), against the reference-time truth.
    set_errors swept_any;
    std::size_t wraps = 0;      ///< steady valid pixels whose |error| > half the alias period
    double wrap_fraction = 0.0; ///< of the steady valid pixels
    edge_spread esf;            ///< across the scene's edge
};

struct layout_report {
    std::string layout;
    capture_meta meta;
    std::vector<double> slot_starts_s; ///< distinct subframe start times, ascending
    double capture_time_s = 0.0;       ///< first slot start to last slot end
    std::size_t pixels = 0;
    std::array<std::size_t, pixel_reason_count> reasons{};
    double valid_fraction = 0.0; ///< of all pixels
    std::size_t surface_pixels = 0, steady_pixels = 0, swept_pixels = 0, interior_pixels = 0;
    double depth_range_m = 0.0;      ///< c / (2 f_g)
    double velocity_range_mps = 0.0; ///< see velocity_range_mps()
    quantity_report velocity, depth;
    std::string estimator; ///< the estimator the reconstruction used
    reconstruction rec;
    velocity_depth_maps truth_reference; ///< at the reference time, NaN only where mixed then
    velocity_depth_maps truth;           ///< steady truth (NaN where an edge crosses)
};

struct layout_comparison {
    std::string scene;
    std::optional<image_line> edge; ///< the edge the resolution is measured across
    std::vector<layout_report> layouts;
    /// Pixels swept in at least one layout (with a surface at the reference time).
    std::size_t swept_any_pixels = 0;
};

/// Distinct start times of the subframes (exposure slots), ascending; starts
/// within 1 ps are one slot.
inline std::vector<double> slot_starts(const capture_meta& meta) {
    std::vector<double> s;
    for (const auto& sf : meta.subframes)
        s.push_back(sf.start_s);
    std::sort(s.begin(), s.end());
    std::vector<double> out;
    for (double t : s)
        if (out.empty() || t - out.back() > 1e-12) out.push_back(t);
    return out;
}

/// First slot start to last slot end [s].
inline double capture_time_s(const capture_meta& meta) {
    const auto s = slot_starts(meta);
    if (s.empty()) throw domain_error("capture_time_s: the capture has no subframes");
    return s.back() + meta.exposure_s - s.front();
}

/// The speed up to which a capture's velocity is unambiguous [m/s]: the
/// smaller of c / (2 f_g T), where the homodyne response sinc(dw T / 2)
/// vanishes (the closed forms' limit), and, when the subframes start at
/// different times, c / (4 f_g g) with g the greatest common divisor of the
/// start-time differences (in whole picoseconds): a speed and one 2 c /
/// (4 f_g g) away give every subframe the same phase drift.
inline double velocity_range_mps(const capture_meta& meta) {
    if (!(meta.illumination_hz > 0) || !(meta.exposure_s > 0))
        throw domain_error("velocity_range_mps: the capture needs a positive f_g and T");
    double range = speed_of_light / (2.0 * meta.illumination_hz * meta.exposure_s);
    std::int64_t g = 0;
    const auto s = slot_starts(meta);
    for (std::size_t i = 1; i < s.size(); ++i)
        g = std::gcd(g, static_cast<std::int64_t>(std::llround((s[i] - s[0]) * 1e12)));
    if (g > 0)
        range = std::min(range, speed_of_light /
                                    (4.0 * meta.illumination_hz * static_cast<double>(g) * 1e-12));
    return range;
}

namespace detail {

inline set_errors errors_over(const std::vector<std::uint8_t>& in_set, const reconstruction& r,
                              const image_buffer<float>& estimate, const image_buffer<float>& sigma,
                              const image_buffer<float>& truth,
                              const std::vector<double>* crlb = nullptr) {
    set_errors s;
    std::vector<double> e, sg, bounds;
    for (std::size_t i = 0; i < in_set.size(); ++i) {
        if (!in_set[i] || !std::isfinite(truth.pixels[i])) continue;
        ++s.pixels;
        if (r.reason.pixels[i] != pixel_reason::ok) continue;
        ++s.valid;
        e.push_back(static_cast<double>(estimate.pixels[i]) - truth.pixels[i]);
        sg.push_back(sigma.pixels[i]);
        if (crlb && !std::isnan((*crlb)[i])) bounds.push_back((*crlb)[i]);
    }
    if (!bounds.empty()) {
        const std::size_t k = bounds.size() / 2;
        std::nth_element(bounds.begin(), bounds.begin() + static_cast<std::ptrdiff_t>(k),
                         bounds.end());
        s.median_crlb = bounds[k];
    }
    if (e.empty()) return s;
    const error_stats st = stats_of(std::move(e), sg);
    s.rmse = st.rmse;
    s.median_abs = st.median_abs;
    s.median_sigma = st.median_sigma;
    s.z_std = st.z_std;
    return s;
}

} // namespace detail

// The body calls dtof::reconstruct, whose body differs with
// DTOF_HAVE_KERNELS_DISPATCH: the same inline namespaces keep the variants apart.
#if defined(DTOF_HAVE_KERNELS_DISPATCH)
inline namespace with_dispatched_kernels {
#else
inline namespace with_header_only_kernels {
#endif

/// Renders `req.sc` through every layout of `req.layouts`, reconstructs each
/// capture and measures it (see the header comment). Throws dtof::layout_error
/// for a name the registry does not know (listing the known ones),
/// domain_error for bad settings, and whatever make_meta, render or
/// reconstruct throw.
inline layout_comparison compare_layouts(const layout_comparison_request& req) {
    if (req.layouts.empty()) throw domain_error("compare_layouts: no layouts to compare");
    if (req.interior_margin_px < 0)
        throw domain_error("compare_layouts: the interior margin must be >= 0 pixels, got " +
                           std::to_string(req.interior_margin_px));
    for (const auto& name : req.layouts)
        (void)layout_registry::global().make(name); // layout_error listing the known names
    layout_comparison out;
    out.scene = req.sc.name;
    std::vector<std::vector<std::uint8_t>> swept_masks;
    for (const auto& name : req.layouts) {
        layout_report rep;
        rep.layout = name;
        meta_request mr = req.capture;
        mr.layout = name;
        const capture_meta meta = make_meta(mr);
        const any_layout layout = layout_of(meta);
        render_options noisy = req.render;
        noisy.noise = true;
        noisy.intensity = true;
        const simulation sim = render(req.sc, req.dev, meta, layout, noisy);
        rep.meta = sim.cap.meta;
        rep.slot_starts_s = slot_starts(meta);
        rep.capture_time_s = capture_time_s(meta);
        rep.depth_range_m = speed_of_light / (2.0 * meta.illumination_hz);
        rep.velocity_range_mps = velocity_range_mps(meta);
        rep.rec = dtof::reconstruct(sim.cap, req.reconstruct);
        rep.estimator = to_string(rep.rec.used);
        // the renderer's truth is at the reference time; the steady truth is
        // NaN where it marks the pixel unsteady
        rep.truth_reference = sim.truth;
        rep.truth = sim.truth;
        for (std::size_t i = 0; i < sim.truth.unsteady.pixels.size(); ++i)
            if (sim.truth.unsteady.pixels[i])
                rep.truth.velocity_mps.pixels[i] = rep.truth.depth_m.pixels[i] =
                    rep.truth.amplitude.pixels[i] = std::numeric_limits<float>::quiet_NaN();
        const reconstruction& r = rep.rec;
        const int W = meta.width, H = meta.height;
        const std::size_t n = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
        rep.pixels = n;
        rep.reasons = r.counts;
        rep.valid_fraction = static_cast<double>(r.valid()) / static_cast<double>(n);

        // pixel sets
        std::vector<std::uint8_t> surface(n, 0), steady(n, 0), swept(n, 0), interior(n, 0);
        for (std::size_t i = 0; i < n; ++i) {
            surface[i] = std::isfinite(rep.truth_reference.depth_m.pixels[i]);
            steady[i] = std::isfinite(rep.truth.depth_m.pixels[i]);
            swept[i] = surface[i] && !steady[i];
            rep.surface_pixels += surface[i];
            rep.steady_pixels += steady[i];
            rep.swept_pixels += swept[i];
        }
        const int m = req.interior_margin_px;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t i = static_cast<std::size_t>(y) * W + x;
                if (!steady[i]) continue;
                bool clear = true;
                for (int dy = -m; dy <= m && clear; ++dy)
                    for (int dx = -m; dx <= m && clear; ++dx) {
                        const int xx = x + dx, yy = y + dy;
                        if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
                        clear = steady[static_cast<std::size_t>(yy) * W + xx] != 0;
                    }
                interior[i] = clear;
                rep.interior_pixels += clear;
            }

        // the Cramer-Rao bound of each interior pixel's demultiplexed
        // measurements: noise-free A + B through the layout, with its noise scale
        render_options quiet = req.render;
        quiet.noise = false;
        quiet.intensity = true;
        const simulation expected = render(req.sc, req.dev, meta, layout, quiet);
        const std::size_t J = meta.subframes.size();
        std::vector<dtof::detail::subframe_image> sums;
        for (std::size_t j = 0; j < J; ++j)
            sums.push_back(dtof::detail::demultiplexed(layout, meta, expected.cap.intensity,
                                                       static_cast<int>(j), true));
        const double floor_e2 =
            2.0 * req.dev.sensor.read_noise_e * req.dev.sensor.read_noise_e +
            2.0 * req.dev.sensor.gain_e_per_dn * req.dev.sensor.gain_e_per_dn / 12.0;
        const measurement_model<harmonic_series, harmonic_series> model{
            meta.illumination_hz, meta.exposure_s, harmonic_series{meta.sensor_harmonics, 0.0},
            harmonic_series{meta.illumination_harmonics, 0.0}, 1.0};
        std::vector<exposure_window> windows;
        for (const auto& s : meta.subframes)
            windows.push_back(model.window(s.sensor_frequency_hz, s.phase_rad, s.start_s));
        const pixel_model<harmonic_series, harmonic_series> pm(model, windows,
                                                               meta.reference_time_s);
        const frequency_plan plan = r.plan;
        constexpr double nan = std::numeric_limits<double>::quiet_NaN();
        std::vector<double> crlb_v(n, nan), crlb_d(n, nan);
        std::vector<double> sigma(J);
        for (std::size_t i = 0; i < n; ++i) {
            if (!interior[i] || r.reason.pixels[i] != pixel_reason::ok) continue;
            bool ok = true;
            for (std::size_t j = 0; j < J && ok; ++j) {
                ok = sums[j].valid.pixels[i] != 0;
                // no scale: a plane read as it stands, scale 1
                const float scale = sums[j].scale.empty() ? 1.0f : sums[j].scale.pixels[i];
                sigma[j] = std::sqrt(scale * (std::max(0.0f, sums[j].value[i]) + floor_e2));
                ok = ok && sigma[j] > 0 && std::isfinite(sigma[j]);
            }
            if (!ok) continue;
            const pixel_parameters p{rep.truth.amplitude.pixels[i],
                                     phase_of_depth(plan, rep.truth.depth_m.pixels[i]),
                                     plan.doppler_shift(rep.truth.velocity_mps.pixels[i])};
            const cramer_rao b = cramer_rao_bound(pm, p, std::span<const double>(sigma));
            crlb_v[i] = b.velocity_mps;
            crlb_d[i] = b.depth_m;
        }

        auto fill = [&](quantity_report& q, const image_buffer<float>& est,
                        const image_buffer<float>& sig, const image_buffer<float>& steady_truth,
                        const image_buffer<float>& ref_truth, const std::vector<double>& crlb,
                        double half_period) {
            q.interior = detail::errors_over(interior, r, est, sig, steady_truth, &crlb);
            q.steady = detail::errors_over(steady, r, est, sig, steady_truth);
            q.swept = detail::errors_over(swept, r, est, sig, ref_truth);
            for (std::size_t i = 0; i < n; ++i)
                if (steady[i] && r.reason.pixels[i] == pixel_reason::ok &&
                    std::isfinite(steady_truth.pixels[i]) &&
                    std::fabs(static_cast<double>(est.pixels[i]) - steady_truth.pixels[i]) >
                        half_period)
                    ++q.wraps;
            q.wrap_fraction =
                q.steady.valid ? static_cast<double>(q.wraps) / static_cast<double>(q.steady.valid)
                               : 0.0;
        };
        fill(rep.velocity, r.velocity_mps, r.velocity_sigma_mps, rep.truth.velocity_mps,
             rep.truth_reference.velocity_mps, crlb_v, rep.velocity_range_mps);
        fill(rep.depth, r.depth_m, r.depth_sigma_m, rep.truth.depth_m, rep.truth_reference.depth_m,
             crlb_d, 0.5 * rep.depth_range_m);

        // effective resolution across the scene's edge (from the reference-time truth)
        const auto edge = find_vertical_edge(rep.truth_reference.depth_m);
        if (!out.edge) out.edge = edge;
        if (edge) {
            rep.velocity.esf = measure_edge_spread(r.velocity_mps, *edge, req.edge);
            rep.depth.esf = measure_edge_spread(r.depth_m, *edge, req.edge);
        } else {
            rep.velocity.esf.why_not = rep.depth.esf.why_not =
                "the scene shows no near-vertical depth edge";
        }
        swept_masks.push_back(std::move(swept));
        out.layouts.push_back(std::move(rep));
    }
    // the pixels swept in any layout: the same set for every layout
    const std::size_t n = out.layouts.front().pixels;
    std::vector<std::uint8_t> any(n, 0);
    for (const auto& mask : swept_masks)
        for (std::size_t i = 0; i < n && i < mask.size(); ++i)
            any[i] = any[i] || mask[i];
    for (std::size_t i = 0; i < n; ++i)
        out.swept_any_pixels += any[i];
    for (auto& rep : out.layouts) {
        if (rep.pixels != n)
            throw domain_error("compare_layouts: the layouts' captures differ in size");
        rep.velocity.swept_any =
            detail::errors_over(any, rep.rec, rep.rec.velocity_mps, rep.rec.velocity_sigma_mps,
                                rep.truth_reference.velocity_mps);
        rep.depth.swept_any = detail::errors_over(
            any, rep.rec, rep.rec.depth_m, rep.rec.depth_sigma_m, rep.truth_reference.depth_m);
    }
    return out;
}

} // namespace with_..._kernels

} // namespace dtof::sim
