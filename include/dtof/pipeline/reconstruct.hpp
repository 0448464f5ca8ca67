#pragma once
// From a capture to velocity, depth and amplitude maps with their per-pixel
// uncertainty (docs/pipeline.md): demultiplex every subframe through the
// capture's layout policy, find the noise of every measurement, optionally
// align the subframes, pick the estimator that is exact for the capture's plan
// and timing, estimate, mark the pixels that cannot be trusted (with the
// reason), optionally denoise.
//
// `automatic` chooses:
//  - the closed forms (quadrature when the capture has heterodyne and homodyne
//    at psi = 0 and pi/2, else the ratio) when they are exact: sinusoidal
//    signals, every subframe they use starting at the same time, and the
//    heterodyne generator phase-synchronous, (f_h - f_g) t_j an integer;
//  - otherwise the per-pixel model fit of the exact forward model (any
//    timing, any harmonics), which reports ambiguous pixels instead of
//    choosing one of several solutions.
//
// The closed forms run in the SIMD pixel kernels: the run-time dispatched
// ones when the program links dtof::kernels_dispatch (which defines
// DTOF_HAVE_KERNELS_DISPATCH), else the header-only ones for the compiler's
// default instruction set. Threads: rows are shared out dynamically; the
// results do not depend on the thread count.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "../align/error.hpp"
#include "../align/subframe.hpp"
#include "../calibrate/paper_method.hpp"
#include "../calibrate/rig_model.hpp"
#include "../core/capture.hpp"
#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../denoise/velocity.hpp"
#include "../estimate/fast_fit.hpp"
#include "../estimate/phase.hpp"
#include "../estimate/ratio.hpp"
#include "../estimate/uncertainty.hpp"
#include "../kernels/reason.hpp"
#include "../layout/registry.hpp"
#include "../model/forward.hpp"
#include "closed_form.hpp"
#include "noise.hpp"
#include "noise_limit.hpp"
#include "options.hpp"
#include "reconstruction.hpp"
#include "roles.hpp"
#include "subframes.hpp"

namespace dtof {

namespace detail {

/// A plane with its invalid pixels as NaN, for the flow and the warp.
inline image_buffer<float> with_nan_holes(const subframe_image& img, int w, int h) {
    image_buffer<float> out(w, h);
    for (std::size_t i = 0; i < out.pixels.size(); ++i)
        out.pixels[i] = img.valid[i] ? img.value[i] : std::numeric_limits<float>::quiet_NaN();
    return out;
}

/// Warps the used subframes (A - B, A + B, saturation flags, noise scale)
/// onto the reference subframe; a pixel without a source becomes invalid.
/// `threads` as reconstruct_options::threads.
inline void align_used_subframes(const any_layout& layout, const capture& cap,
                                 const std::vector<int>& used, const alignment_options& options,
                                 std::vector<subframe_image>& values,
                                 std::vector<subframe_image>& sums,
                                 std::vector<subframe_image>& saturation, alignment_report& report,
                                 int threads) {
    const capture_meta& meta = cap.meta;
    if (cap.intensity.pixels.empty())
        throw align_error(
            "alignment needs the capture's intensity planes (A + B, \"intensity\" in meta.json), "
            "which this capture does not have: A - B differs between heterodyne and homodyne "
            "subframes and cannot be matched by a flow");
    const int w = meta.width, h = meta.height;
    const int ref = reference_subframe(meta);
    const double t_ref = meta.subframes[static_cast<std::size_t>(ref)].start_s;
    const subframe_image ref_sum = sums[static_cast<std::size_t>(ref)].empty()
                                       ? demultiplexed(layout, meta, cap.intensity, ref, false)
                                       : sums[static_cast<std::size_t>(ref)];
    const image_buffer<float> ref_intensity = with_nan_holes(ref_sum, w, h);
    report.applied = true;
    report.reference = ref;
    report.subframes.resize(meta.subframes.size());
    for (std::size_t j = 0; j < meta.subframes.size(); ++j)
        report.subframes[j].subframe = static_cast<int>(j);
    // subframes exposed together share one scene, hence one flow
    std::vector<std::pair<double, subframe_alignment>> by_start;
    for (int j : used) {
        const auto u = static_cast<std::size_t>(j);
        const double start = meta.subframes[u].start_s;
        if (start == t_ref) continue;
        const subframe_alignment* a = nullptr;
        for (const auto& [t, found] : by_start)
            if (t == start) a = &found;
        if (!a) {
            const image_buffer<float> moving = with_nan_holes(sums[u], w, h);
            by_start.emplace_back(
                start, align_subframe(ref_intensity.view(), moving.view(), options, threads));
            a = &by_start.back().second;
        }
        auto& entry = report.subframes[u];
        entry.warped = true;
        entry.mean_displacement_px = a->mean_displacement_px;
        entry.max_displacement_px = a->max_displacement_px;
        entry.dropped = a->dropped;
        auto warp_in_place = [&](subframe_image& img) {
            if (img.empty()) return;
            const image_buffer<float> warped = a->apply(with_nan_holes(img, w, h).view());
            if (!img.scale.empty()) img.scale = a->apply(img.scale.view());
            for (std::size_t i = 0; i < warped.pixels.size(); ++i) {
                const float v = warped.pixels[i];
                // NaN where the source was invalid, hidden, or outside the frame
                img.valid[i] = std::isfinite(v) ? 1 : 0;
                img.value.own().pixels[i] = std::isfinite(v) ? v : 0.0f;
            }
        };
        warp_in_place(values[u]);
        warp_in_place(sums[u]);
        warp_in_place(saturation[u]);
    }
}

/// The rig model's static offset (calibration.hpp, rig_model_parameters::
/// reference_leak) removed from every used subframe's A - B.
inline void subtract_reference_leak(const calibration& cal, const capture_meta& meta,
                                    const plan_roles& roles, const std::vector<int>& used,
                                    std::vector<subframe_image>& values, reconstruction& out) {
    if (cal.rig.reference_leak.empty()) return;
    if (roles.m0 < 0 || roles.m90 < 0)
        throw calibration_error("the calibration's static offsets scale with the homodyne "
                                "magnitude, which needs homodyne psi = 0 and pi/2 subframes");
    const double T = cal.rig.exposure_s;
    // the homodyne magnitude before any subtraction (m0 and m90 are corrected too)
    const std::vector<float> m0 = values[static_cast<std::size_t>(roles.m0)].value.to_vector();
    const std::vector<float> m90 = values[static_cast<std::size_t>(roles.m90)].value.to_vector();
    // per subframe: sum_k Re{sigma_k W_k(j)} per unit homodyne magnitude
    std::vector<double> per_magnitude(meta.subframes.size(), 0.0);
    for (int j : used) {
        const subframe& s = meta.subframes[static_cast<std::size_t>(j)];
        const double sensor_cycles = fractional_cycles(s.sensor_frequency_hz, s.start_s + 0.5 * T);
        double o = 0.0;
        for (std::size_t k = 1; k <= cal.rig.reference_leak.size(); ++k) {
            const double kd = static_cast<double>(k);
            const double a = two_pi * frac(kd * sensor_cycles) + kd * s.phase_rad;
            const harmonic& h = cal.rig.reference_leak[k - 1];
            o += h.amplitude * window_gain(kd * s.sensor_frequency_hz * T, 0.0, T) *
                 std::cos(a + h.phase_rad);
        }
        per_magnitude[static_cast<std::size_t>(j)] = o;
    }
    for (int j : used) {
        auto& v = values[static_cast<std::size_t>(j)];
        const double o = per_magnitude[static_cast<std::size_t>(j)];
        auto& own = v.value.own();
        for (std::size_t i = 0; i < own.pixels.size(); ++i)
            own.pixels[i] -= static_cast<float>(
                o * std::hypot(static_cast<double>(m0[i]), static_cast<double>(m90[i])));
    }
    out.calibration_applied.push_back(
        "static offsets (the reference's leak of constant light) subtracted from the raw "
        "readings");
}

/// Depth with each pixel's fixed-pattern phase removed; a pixel the
/// calibration does not cover becomes no_data.
inline void remove_fixed_pattern(const calibration& cal, const capture_meta& meta,
                                 reconstruction& out) {
    const double per_rad = speed_of_light / (2.0 * two_pi * meta.illumination_hz);
    const double range = speed_of_light / (2.0 * meta.illumination_hz);
    for (std::size_t i = 0; i < out.depth_m.pixels.size(); ++i) {
        const float delta = cal.fixed_pattern_rad.pixels[i];
        if (!std::isfinite(delta)) {
            if (out.reason.pixels[i] == pixel_reason::ok)
                out.reason.pixels[i] = pixel_reason::no_data;
            continue;
        }
        float& d = out.depth_m.pixels[i];
        if (!std::isfinite(d)) continue;
        double c = static_cast<double>(d) - per_rad * static_cast<double>(delta);
        c -= range * std::floor(c / range); // within the unambiguous range [0, c / 2 f_g)
        d = static_cast<float>(c);
    }
    out.calibration_applied.push_back("each pixel's fixed-pattern phase removed from its depth");
}

inline double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

} // namespace detail

// The body differs with DTOF_HAVE_KERNELS_DISPATCH: an inline namespace per variant
// makes translation units that disagree fail to link instead of breaking the ODR.
#if defined(DTOF_HAVE_KERNELS_DISPATCH)
inline namespace with_dispatched_kernels {
#else
inline namespace with_header_only_kernels {
#endif

/// Reconstructs a capture. Throws dtof::error (layout_error, plan_error,
/// domain_error, align_error) when the capture cannot be used as asked.
inline reconstruction reconstruct(const capture& cap, const reconstruct_options& options = {}) {
    using clock = std::chrono::steady_clock;
    const auto started = clock::now();
    const capture_meta& meta = cap.meta;
    const any_layout layout = layout_of(meta);
    layout.validate(meta, cap.raw.planes);
    const std::size_t raw_size = static_cast<std::size_t>(cap.raw.planes) *
                                 static_cast<std::size_t>(cap.raw.height) *
                                 static_cast<std::size_t>(cap.raw.width);
    if (cap.raw.pixels.size() != raw_size)
        throw domain_error("the raw planes hold " + std::to_string(cap.raw.pixels.size()) +
                           " samples for " + std::to_string(cap.raw.planes) + " x " +
                           std::to_string(cap.raw.height) + " x " + std::to_string(cap.raw.width));
    if (!cap.intensity.pixels.empty() &&
        (cap.intensity.planes != cap.raw.planes || cap.intensity.height != cap.raw.height ||
         cap.intensity.width != cap.raw.width || cap.intensity.pixels.size() != raw_size))
        throw domain_error("the intensity planes (\"intensity\", A + B) are " +
                           std::to_string(cap.intensity.planes) + " x " +
                           std::to_string(cap.intensity.height) + " x " +
                           std::to_string(cap.intensity.width) + " but the raw planes " +
                           std::to_string(cap.raw.planes) + " x " + std::to_string(cap.raw.height) +
                           " x " + std::to_string(cap.raw.width));
    plan_roles roles = find_roles(meta);
    if (options.calibration && options.calibration->method == calibration_method::rig_model &&
        calibration_mismatch(options.calibration->plan, meta).empty()) {
        // The roles are the calibration plan's: a sweep's capture offsets every subframe by a
        // common phase and frequency, which the rig model's fit takes as programmed.
        capture_meta nominal = meta;
        nominal.subframes = options.calibration->plan.subframes;
        roles = find_roles(nominal);
    }
    if (!roles.plan) throw domain_error(roles.plan_problem);
    if (!(options.min_snr >= 0) || !(options.max_speed_mps > 0))
        throw domain_error("min_snr must be >= 0 and max_speed_mps > 0");
    if (options.threads < 0)
        throw domain_error("threads must be >= 0 (0: one per core), got " +
                           std::to_string(options.threads));

    reconstruction out;
    out.plan = *roles.plan;
    out.requested = options.estimator;
    const calibration* cal = options.calibration;
    if (cal) {
        const std::string why = calibration_mismatch(cal->plan, meta);
        if (!why.empty())
            throw calibration_error("the calibration (" + std::string(to_string(cal->method)) +
                                    ", " + cal->created_utc +
                                    ") does not belong to this capture: " + why);
        if (cal->fixed_pattern_rad.width != meta.width ||
            cal->fixed_pattern_rad.height != meta.height)
            throw calibration_error("the calibration's fixed-pattern map is " +
                                    std::to_string(cal->fixed_pattern_rad.width) + " x " +
                                    std::to_string(cal->fixed_pattern_rad.height) +
                                    ", the capture " + std::to_string(meta.width) + " x " +
                                    std::to_string(meta.height));
    }
    const bool rig_calibrated = cal && cal->method == calibration_method::rig_model;

    // ---- which estimator ------------------------------------------------------------------
    const auto ratio_check = check_closed_form(meta, roles, false);
    const auto quad_check = check_closed_form(meta, roles, true);
    auto require_roles = [&](bool quadrature) {
        if (roles.h0 < 0 || roles.m0 < 0 || roles.m90 < 0 || (quadrature && roles.h90 < 0))
            throw domain_error("estimator " + to_string(options.estimator) +
                               " needs heterodyne psi = 0" + (quadrature ? " and pi/2" : "") +
                               " and homodyne psi = 0 and pi/2 subframes; this capture has " +
                               (roles.h0 < 0    ? "no heterodyne psi = 0"
                                : roles.m0 < 0  ? "no homodyne psi = 0"
                                : roles.m90 < 0 ? "no homodyne psi = pi/2"
                                                : "no heterodyne psi = pi/2") +
                               " subframe");
    };
    switch (options.estimator) {
    case estimator_kind::automatic:
        if (rig_calibrated) {
            // the closed forms hold for sinusoids; the calibrated rig has harmonics
            out.used = estimator_kind::fit;
            out.choice = "model fit: the calibration's rig model (harmonics, exposure)";
        } else if (quad_check.exact) {
            out.used = estimator_kind::quadrature;
            out.choice = quad_check.reason;
        } else if (ratio_check.exact) {
            out.used = estimator_kind::ratio;
            out.choice = ratio_check.reason;
        } else {
            out.used = estimator_kind::fit;
            out.choice = "model fit: " + (roles.h0 >= 0 && roles.m0 >= 0 && roles.m90 >= 0
                                              ? ratio_check.reason
                                              : quad_check.reason);
        }
        break;
    case estimator_kind::ratio:
    case estimator_kind::linear:
        require_roles(false);
        out.used = options.estimator;
        out.choice = "requested";
        if (!ratio_check.exact)
            out.warnings.push_back(ratio_check.reason + ": the ratio is biased");
        if (options.estimator == estimator_kind::linear)
            out.warnings.push_back("the linear formula errs by |r|, 1 % at " +
                                   std::to_string(out.plan.linear_error_speed_mps(0.01)) + " m/s");
        break;
    case estimator_kind::quadrature:
        require_roles(true);
        out.used = estimator_kind::quadrature;
        out.choice = "requested";
        if (!quad_check.exact)
            out.warnings.push_back(quad_check.reason + ": the quadrature ratio is biased");
        break;
    case estimator_kind::fit:
        out.used = estimator_kind::fit;
        out.choice = "requested";
        break;
    }
    if (rig_calibrated && out.used != estimator_kind::fit)
        out.warnings.push_back("the closed forms do not use the calibration's harmonics and "
                               "exposure; only its static offsets and fixed pattern are applied");
    if (out.used == estimator_kind::fit && meta.subframes.size() < 3)
        throw domain_error("the model fit needs at least 3 subframes; the capture has " +
                           std::to_string(meta.subframes.size()));
    const bool fitting = out.used == estimator_kind::fit;

    // ---- demultiplex -------------------------------------------------------------------------
    auto stage = clock::now();
    std::vector<int> used;
    if (fitting) {
        for (std::size_t j = 0; j < meta.subframes.size(); ++j)
            used.push_back(static_cast<int>(j));
    } else {
        used = {roles.h0, roles.m0, roles.m90};
        if (out.used == estimator_kind::quadrature) used.push_back(roles.h90);
    }
    const std::size_t npix =
        static_cast<std::size_t>(meta.width) * static_cast<std::size_t>(meta.height);
    const bool have_intensity = !cap.intensity.pixels.empty();
    const std::size_t nsub = meta.subframes.size();
    std::vector<detail::subframe_image> values(nsub), sums(nsub), saturation(nsub);
    plane_stack<std::uint8_t> saturation_raw;
    const bool have_dn = cap.raw_dn.size() == cap.raw.pixels.size() && !cap.raw_dn.empty();
    if ((have_intensity && meta.full_well_e) || have_dn) {
        // flag each raw sample whose fuller bucket, (A + B + |A - B|) / 2, reached the
        // well, or whose digital number is at the ADC's top code
        saturation_raw =
            plane_stack<std::uint8_t>(cap.raw.planes, cap.raw.height, cap.raw.width,
                                      std::vector<std::uint8_t>(cap.raw.pixels.size(), 0));
        const double limit = meta.full_well_e
                                 ? *meta.full_well_e * (1.0 - detail::saturation_margin)
                                 : std::numeric_limits<double>::infinity();
        const int top = meta.saturation_dn.value_or(65535);
        std::uint8_t* flag = saturation_raw.pixels.data();
        const float* sum = cap.intensity.pixels.data();
        const float* diff = cap.raw.pixels.data();
        const std::size_t n = saturation_raw.pixels.size();
        // one loop per case, so that each is a plain loop the compiler vectorises; in
        // float, against the smallest float at or above the limit (the same test)
        float limit_f = limit > std::numeric_limits<float>::max()
                            ? std::numeric_limits<float>::infinity()
                            : static_cast<float>(limit);
        if (static_cast<double>(limit_f) < limit)
            limit_f = std::nextafter(limit_f, std::numeric_limits<float>::infinity());
        if (have_intensity) detail::flag_at_or_above(flag, sum, diff, n, limit_f);
        if (have_dn)
            for (std::size_t i = 0; i < n; ++i)
                flag[i] |= cap.raw_dn[i] >= top ? 1 : 0;
    }
    {
        // every used subframe's values, sums and flags are demultiplexed on their own: the
        // pieces are shared out to the threads (each writes only its own images)
        const int workers = detail::thread_count(options.threads);
        std::vector<std::pair<int, int>> pieces; // (subframe, 0 values / 1 sums / 2 flags)
        for (int j : used) {
            pieces.emplace_back(j, 0);
            if (have_intensity) pieces.emplace_back(j, 1);
            if (!saturation_raw.pixels.empty()) pieces.emplace_back(j, 2);
        }
        detail::parallel_rows(static_cast<int>(pieces.size()), workers, {}, [&](int k) {
            const auto [j, what] = pieces[static_cast<std::size_t>(k)];
            const auto u = static_cast<std::size_t>(j);
            if (what == 0)
                values[u] = detail::demultiplexed(layout, meta, cap.raw, j, true);
            else if (what == 1)
                sums[u] = detail::demultiplexed(layout, meta, cap.intensity, j, false);
            else
                saturation[u] = detail::demultiplexed_flags(layout, meta, saturation_raw, j);
        });
        // the fit and the alignment read the flags as values
        if (fitting || options.align)
            for (auto& s : saturation)
                detail::flags_as_values(s);
    }
    out.seconds.demultiplex = detail::seconds_since(stage);
    if (rig_calibrated) detail::subtract_reference_leak(*cal, meta, roles, used, values, out);
    if (cal && cal->method == calibration_method::paper) {
        if (roles.m0 < 0 || roles.m90 < 0)
            throw calibration_error("the paper's static offsets need homodyne psi = 0 and pi/2 "
                                    "subframes");
        for (const auto& t : cal->paper.static_offsets) {
            auto& v = values[static_cast<std::size_t>(t.subframe)];
            if (v.empty()) continue;
            (void)v.value.own();
            apply_paper_static_offsets(cal->paper, t.subframe, v.value.owned.view(),
                                       values[static_cast<std::size_t>(roles.m0)].value.view(),
                                       values[static_cast<std::size_t>(roles.m90)].value.view());
        }
        out.calibration_applied.push_back(
            "the paper's static offset tables subtracted from the heterodyne readings");
    }

    // ---- noise: var(A - B) of every used measurement -------------------------------------
    stage = clock::now();
    const double floor_e2 = documented_floor_e2(meta);
    std::vector<float> level; // the estimated model's signal level per pixel
    if (meta.noise_free) {
        out.noise.source = noise_source::exact;
        out.noise.method = "the capture says \"noise_free\": true; the planes are exact";
    } else if (have_intensity) {
        out.noise.source = noise_source::intensity;
        out.noise.shot_gain = 1.0;
        out.noise.floor_e2 = floor_e2;
        out.noise.method = "shot noise A + B from the intensity planes, plus 2 read^2 + 2 step^2 "
                           "/ 12 from \"read_noise_e\" and \"adc_step_e\"";
    } else {
        std::vector<std::vector<float>> v(nsub);
        std::vector<std::vector<std::uint8_t>> ok(nsub);
        for (int j : used) {
            v[static_cast<std::size_t>(j)] = values[static_cast<std::size_t>(j)].value.to_vector();
            ok[static_cast<std::size_t>(j)] = values[static_cast<std::size_t>(j)].valid.pixels;
        }
        level = signal_level(meta, v, ok);
        if (homodyne_phases_balance(meta))
            out.noise = estimate_noise(layout, meta, cap.raw, used, level);
        if (out.noise.source == noise_source::estimated) {
            // the level's own noise inflates it: E[P^2] = P_true^2 + 2 var; correct once, refit
            auto debias = [&](std::vector<float>& lv) {
                for (auto& l : lv)
                    if (std::isfinite(l)) {
                        const double p2 = static_cast<double>(l) * l - 2.0 * out.noise.variance(l);
                        l = static_cast<float>(std::sqrt(std::max(p2, 0.0)));
                    }
            };
            std::vector<float> corrected = level;
            debias(corrected);
            const noise_model refit = estimate_noise(layout, meta, cap.raw, used, corrected);
            if (refit.source == noise_source::estimated) {
                out.noise = refit;
                level = signal_level(meta, v, ok);
                debias(level);
            }
        }
        if (out.noise.source == noise_source::unknown)
            out.not_applied.push_back(
                "min_snr and the sigma maps: the capture has no intensity planes, and " +
                (homodyne_phases_balance(meta)
                     ? "too few usable samples (" + std::to_string(out.noise.samples) +
                           ") to estimate its noise"
                     : std::string("its homodyne phases do not balance (psi = 0 and pi/2, or four "
                                   "phases), so the data give no per-pixel light level to "
                                   "estimate the noise from")) +
                "; only an exactly zero denominator is low_signal");
    }
    if (out.noise.source == noise_source::exact)
        out.not_applied.push_back("min_snr: the capture is noise-free, so only an exactly zero "
                                  "denominator is low_signal");
    const bool have_noise =
        out.noise.source == noise_source::intensity || out.noise.source == noise_source::estimated;
    // variance of subframe j's value at pixel i [electrons^2]
    auto variance = [&](std::size_t j, std::size_t i) -> double {
        if (!have_noise) return 0.0;
        const double scale = values[j].scale.empty() ? 1.0 : values[j].scale[i];
        const double base = out.noise.source == noise_source::intensity
                                ? out.noise.variance(sums[j].value[i])
                                : out.noise.variance(level[i]);
        return (std::isfinite(scale) ? scale : 1.0) * base;
    };
    out.seconds.noise = detail::seconds_since(stage);

    if (options.align) {
        stage = clock::now();
        detail::align_used_subframes(layout, cap, used, options.alignment, values, sums, saturation,
                                     out.alignment, options.threads);
        out.seconds.align = detail::seconds_since(stage);
    }

    // ---- per-pixel estimation ----------------------------------------------------------------
    stage = clock::now();
    const frequency_plan plan = out.plan;
    const double T = meta.exposure_s;
    const double t_ref = meta.reference_time_s;
    // the nominal fundamentals g_1 c_1 scale every A - B of the model
    const double gain =
        rig_calibrated
            ? 1.0
            : (meta.illumination_harmonics.empty() ? 1.0
                                                   : meta.illumination_harmonics[0].amplitude) *
                  (meta.sensor_harmonics.empty() ? 1.0 : meta.sensor_harmonics[0].amplitude);
    if (!(gain > 0) || !std::isfinite(gain))
        throw domain_error(
            "the fundamental amplitudes of \"illumination.harmonics\" and \"sensor_harmonics\" "
            "must be positive; their product is " +
            std::to_string(gain));
    const int threads = detail::thread_count(options.threads);

    std::optional<tabulated_fitter<harmonic_series, harmonic_series>> fitter;
    std::optional<tabulated_fitter<rig_harmonics, rig_harmonics>> rig_fitter; ///< calibrated rig
    if (fitting) {
        fit_options fo;
        fo.max_speed_mps = options.max_speed_mps;
        // measurements are divided by each pixel's sigma, so unit noise fits them all
        fo.noise_sigma = have_noise ? 1.0 : 0.0;
        fo.tabulated = !options.reference_fit;
        if (out.noise.source == noise_source::unknown)
            out.not_applied.push_back(
                "the fit's noise test: without a noise model it accepts only solutions that "
                "explain the data exactly, so noisy pixels come out not_converged");
        auto windows_of = [&](const auto& model) {
            std::vector<exposure_window> windows;
            for (const auto& s : meta.subframes)
                windows.push_back(model.window(s.sensor_frequency_hz, s.phase_rad, s.start_s));
            return windows;
        };
        if (rig_calibrated) {
            // the rig model leaves out the waveforms' cross terms, ~4e-6 of the signal each
            fo.model_tolerance = 3e-5;
            const auto model = detail::rig_forward_model(meta.illumination_hz, cal->rig.exposure_s,
                                                         cal->rig.correlation_harmonics);
            rig_fitter.emplace(model, windows_of(model), t_ref, fo);
            out.calibration_applied.push_back(
                "the model fit uses the calibration's " +
                std::to_string(cal->rig.correlation_harmonics.size()) +
                " correlation harmonics and its exposure");
        } else {
            const measurement_model<harmonic_series, harmonic_series> model{
                meta.illumination_hz, T, harmonic_series{meta.sensor_harmonics, 0.0},
                harmonic_series{meta.illumination_harmonics, 0.0}, 1.0};
            fitter.emplace(model, windows_of(model), t_ref, fo);
        }
    }

    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    out.velocity_mps = image_buffer<float>(meta.width, meta.height, nan);
    out.depth_m = image_buffer<float>(meta.width, meta.height, nan);
    out.amplitude = image_buffer<float>(meta.width, meta.height, nan);
    out.velocity_sigma_mps = image_buffer<float>(meta.width, meta.height, nan);
    out.depth_sigma_m = image_buffer<float>(meta.width, meta.height, nan);
    out.reason = image_buffer<pixel_reason>(meta.width, meta.height, pixel_reason::ok);

    const double t_mid_phase =
        roles.m0 >= 0 ? meta.subframes[static_cast<std::size_t>(roles.m0)].start_s + 0.5 * T : 0.0;

    // The closed forms: kernel, validity and sigma maps per band of rows (closed_form.hpp)
    const bool closed_form_counted =
        !fitting && !rig_calibrated && !(cal && cal->method == calibration_method::paper);
    if (!fitting)
        pipeline_detail::closed_form_rows(
            pipeline_detail::closed_form_inputs{meta, plan, out.used, roles, values, sums,
                                                saturation, level, options, have_intensity,
                                                have_noise, gain, t_mid_phase, t_ref, threads},
            out, closed_form_counted);

    auto solve_pixel = [&](std::size_t i, std::vector<double>& y, std::vector<double>& var) {
        for (int j : used) {
            const auto u = static_cast<std::size_t>(j);
            // a sample, or its A + B, not finite there
            if (!values[u].valid[i] || (have_intensity && !sums[u].valid[i]))
                return pixel_reason::no_data;
        }
        for (int j : used) {
            const auto& s = saturation[static_cast<std::size_t>(j)];
            if (!s.empty() && !(s.value[i] == 0.0f)) return pixel_reason::saturated;
        }
        for (std::size_t k = 0; k < used.size(); ++k) {
            const auto u = static_cast<std::size_t>(used[k]);
            y[k] = values[u].value[i];
            var[k] = variance(u, i);
            if (!std::isfinite(var[k])) return pixel_reason::no_data;
        }
        if (fitting) {
            double mean_var = 0.0;
            for (double v : var)
                mean_var += v;
            mean_var /= static_cast<double>(var.size());
            const double scale = mean_var > 0 ? std::sqrt(mean_var) : 1.0;
            for (std::size_t k = 0; k < used.size(); ++k) {
                y[k] /= scale;
                var[k] /= scale * scale;
            }
            const fit_result f = rig_fitter ? rig_fitter->fit(y) : fitter->fit(y);
            switch (f.status) {
            case fit_status::ok:
                break;
            case fit_status::ambiguous:
                return pixel_reason::ambiguous;
            case fit_status::not_converged:
                return pixel_reason::not_converged;
            case fit_status::no_signal:
                return pixel_reason::low_signal;
            }
            const double amp = f.amplitude * scale;
            // the fitted homodyne magnitude against the noise of one measurement
            if (amp == 0.0 || (have_noise && !(amp * gain * 0.5 * T >= options.min_snr * scale)))
                return pixel_reason::low_signal;
            if (!std::isfinite(f.velocity_mps) || std::fabs(f.velocity_mps) > options.max_speed_mps)
                return pixel_reason::out_of_range;
            out.velocity_mps.pixels[i] = static_cast<float>(f.velocity_mps);
            out.depth_m.pixels[i] = static_cast<float>(f.depth_m);
            out.amplitude.pixels[i] = static_cast<float>(amp);
            if (have_noise) {
                for (double& v : var)
                    v = std::sqrt(v); // the noise std of each scaled measurement
                const pixel_parameters at{f.amplitude, f.phase_ref_rad, f.doppler_shift_rad_s};
                const estimate_sigma sg =
                    rig_fitter ? rig_fitter->sigma(at, var) : fitter->sigma(at, var);
                out.velocity_sigma_mps.pixels[i] = static_cast<float>(sg.velocity_mps);
                out.depth_sigma_m.pixels[i] = static_cast<float>(sg.depth_m);
            } else if (out.noise.source == noise_source::exact) {
                out.velocity_sigma_mps.pixels[i] = out.depth_sigma_m.pixels[i] = 0.0f;
            }
            return pixel_reason::ok;
        }
        return pixel_reason::no_data; // the closed forms: pipeline_detail::closed_form_rows
    };

    detail::parallel_rows(fitting ? meta.height : 0, threads, options.progress, [&](int row) {
        std::vector<double> y(used.size()), var(used.size());
        for (int x = 0; x < meta.width; ++x) {
            const std::size_t i = static_cast<std::size_t>(row) * meta.width + x;
            out.reason.pixels[i] = solve_pixel(i, y, var);
        }
    });

    if (rig_calibrated) detail::remove_fixed_pattern(*cal, meta, out);
    if (cal && cal->method == calibration_method::paper) {
        apply_paper_response(cal->paper, meta.illumination_hz, out.depth_m.view(),
                             out.velocity_mps.view());
        for (std::size_t i = 0; i < npix; ++i)
            if (out.reason.pixels[i] == pixel_reason::ok &&
                !(std::isfinite(out.depth_m.pixels[i]) &&
                  std::isfinite(out.velocity_mps.pixels[i])))
                out.reason.pixels[i] = pixel_reason::no_data;
        out.calibration_applied.push_back("the paper's per-pixel phase polynomial and Doppler gain "
                                          "applied to depth and velocity");
    }
    for (std::size_t i = 0; i < (closed_form_counted ? 0 : npix); ++i) {
        const auto r = out.reason.pixels[i];
        ++out.counts[static_cast<std::size_t>(r)];
        if (r != pixel_reason::ok)
            out.velocity_mps.pixels[i] = out.depth_m.pixels[i] = out.amplitude.pixels[i] =
                out.velocity_sigma_mps.pixels[i] = out.depth_sigma_m.pixels[i] = nan;
    }
    out.seconds.estimate = detail::seconds_since(stage);

    // pooling reads the raw measurements of the closed forms as estimated, with their noise
    const bool closed = out.used == estimator_kind::quadrature || out.used == estimator_kind::ratio;
    const bool poolable = closed && have_noise && !cal;
    if (options.denoise && options.denoiser == denoise_method::pooled && !poolable)
        out.not_applied.push_back(
            "the pooled denoiser: it needs the ratio or quadrature estimator, a known noise and "
            "no calibration; the binning non-local means ran instead");
    if (options.denoise && poolable && options.denoiser != denoise_method::binning_nlm) {
        stage = clock::now();
        const bool quad = out.used == estimator_kind::quadrature;
        const int w = meta.width, h = meta.height;
        // The variances without the layout's noise scale: a sum over a window of resampled
        // values has the variance of the samples before resampling (pooled.hpp).
        std::array<image_buffer<float>, 4> var;
        const std::array<int, 4> role{roles.h0, roles.h90, roles.m0, roles.m90};
        for (std::size_t k = 0; k < 4; ++k) {
            if (k == 1 && !quad) continue;
            const auto u = static_cast<std::size_t>(role[k]);
            var[k] = image_buffer<float>(w, h, 0.0f);
            for (std::size_t i = 0; i < npix; ++i)
                var[k].pixels[i] = static_cast<float>(out.noise.source == noise_source::intensity
                                                          ? out.noise.variance(sums[u].value[i])
                                                          : out.noise.variance(level[i]));
        }
        // pooled: every pixel whose measurements are sound, whatever its own ratio gave
        // (pooled.hpp); estimated: the valid pixels
        image_buffer<std::uint8_t> usable(w, h, std::uint8_t{0}), wanted(w, h, std::uint8_t{0});
        for (std::size_t i = 0; i < npix; ++i) {
            const pixel_reason why = out.reason.pixels[i];
            wanted.pixels[i] = why == pixel_reason::ok ? 1 : 0;
            usable.pixels[i] = why == pixel_reason::ok || why == pixel_reason::out_of_range ||
                                       why == pixel_reason::low_signal
                                   ? 1
                                   : 0;
        }
        auto plane = [&](int j) { return values[static_cast<std::size_t>(j)].value.view(); };
        auto read = [](const auto& b) { return b.view(); };
        const image_view<const float> none{};
        const pooled_measurements pm{plane(roles.h0), quad ? plane(roles.h90) : none,
                                     plane(roles.m0), plane(roles.m90),
                                     read(var[0]),    quad ? read(var[1]) : none,
                                     read(var[2]),    read(var[3]),
                                     read(usable),    read(wanted)};
        pooled_maps p =
            pooled_denoise(plan, quad ? pooled_estimator::quadrature : pooled_estimator::ratio, pm,
                           t_mid_phase - t_ref, options.pooling, threads);
        out.raw_velocity_mps = out.velocity_mps;
        std::vector<double> sigmas, amplitudes;
        for (std::size_t i = 0; i < npix; ++i) {
            if (!wanted.pixels[i]) continue;
            sigmas.push_back(out.velocity_sigma_mps.pixels[i]);
            amplitudes.push_back(out.amplitude.pixels[i]);
            // where nothing could be pooled the raw estimate and its sigma stay
            if (!std::isfinite(p.velocity.pixels[i]) || !std::isfinite(p.depth.pixels[i])) continue;
            out.velocity_mps.pixels[i] = p.velocity.pixels[i];
            out.depth_m.pixels[i] = p.depth.pixels[i];
            out.velocity_sigma_mps.pixels[i] = p.velocity_sigma.pixels[i];
            out.depth_sigma_m.pixels[i] = p.depth_sigma.pixels[i];
        }
        out.denoising.applied = true;
        out.denoising.pooled = true;
        // the raw noise at the median amplitude, as the non-local means reports it
        out.denoising.noise_sigma_mps = detail::median_of(sigmas);
        out.denoising.reference_amplitude = detail::median_of(amplitudes);
        out.sigma_describes_denoised = true;
        out.seconds.denoise = detail::seconds_since(stage);
    } else if (options.denoise) {
        stage = clock::now();
        const velocity_guides guides{out.amplitude.view(), out.depth_m.view()};
        denoised_velocity d =
            denoise_velocity(out.velocity_mps.view(), guides, options.denoising, threads);
        out.raw_velocity_mps = std::move(out.velocity_mps);
        out.velocity_mps = std::move(d.velocity);
        out.denoising.applied = true;
        out.denoising.noise_sigma_mps = d.noise_sigma;
        out.denoising.reference_amplitude = d.reference_amplitude;
        out.sigma_describes_denoised = false;
        out.seconds.denoise = detail::seconds_since(stage);
    }
    out.velocity_noise = assess_velocity_noise(out);
    if (out.velocity_noise.noise_limited)
        out.warnings.push_back(noise_limited_warning(out.velocity_noise));
    out.seconds.total = detail::seconds_since(started);
    if (options.progress) options.progress(1.0);
    return out;
}

} // inline namespace
} // namespace dtof
