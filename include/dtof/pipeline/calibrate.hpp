#pragma once
// Fitting a calibration from a sweep of a static target (docs/calibration.md):
// captures of a flat target at a known distance, the generator's sensor
// modulation stepped in phase (emulating depths) and frequency (a sensor
// frequency offset df on a static target is exactly a radial velocity
// v = -c df / (2 f_g), harmonics included).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <chrono>
#include <cmath>
#include <ctime>
#include <set>

#include "../calibrate/calibration.hpp"
#include "../calibrate/paper_method.hpp"
#include "../calibrate/rig_model.hpp"
#include "../core/capture.hpp"
#include "../core/view.hpp"
#include "reconstruct.hpp"

namespace dtof {

struct calibrate_options {
    calibration_method method = calibration_method::rig_model;
    /// rig_model: correlation harmonics fitted (1 .. 9). The sweep must
    /// separate them: see docs/calibration.md, "How many phase steps".
    int harmonics = 5;
    /// paper: degree of the per-pixel phase polynomial (the paper: 5).
    int polynomial_degree = 5;
    /// A sweep whose readings the calibration leaves further from their
    /// prediction than this many noise sigmas (RMS) is refused: the target moved,
    /// or the rig is not what the model can describe.
    double max_normalised_rms = 4.0;
    int threads = 0; ///< 0: one per core
    /// Reconstruct every sweep capture with and without the calibration to
    /// report its residual per step (calibration_step).
    bool step_residuals = true;
    /// Written into the calibration; empty: the current UTC time.
    std::string created_utc;
};

namespace detail {

inline std::string utc_now() {
    const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

/// Demultiplexes every subframe of a sweep capture; the variance from its
/// A + B and documented read noise where it has intensity planes.
inline sweep_frame sweep_frame_of(const capture& cap, const calibration_step& step) {
    sweep_frame f;
    f.meta = cap.meta;
    f.step = step;
    const any_layout layout = layout_of(cap.meta);
    layout.validate(cap.meta, cap.raw.planes);
    const bool sums = !cap.intensity.pixels.empty();
    const double floor_e2 = documented_floor_e2(cap.meta);
    for (std::size_t j = 0; j < cap.meta.subframes.size(); ++j) {
        subframe_image v = demultiplexed(layout, cap.meta, cap.raw, static_cast<int>(j), false);
        f.values.push_back(std::move(v.value.own()));
        f.valid.push_back(std::move(v.valid));
        if (sums && !cap.meta.noise_free) {
            subframe_image s =
                demultiplexed(layout, cap.meta, cap.intensity, static_cast<int>(j), false);
            image_buffer<float> var(cap.meta.width, cap.meta.height);
            for (std::size_t i = 0; i < var.pixels.size(); ++i)
                var.pixels[i] = static_cast<float>(std::max(0.0f, s.value[i]) + floor_e2);
            f.variance.push_back(std::move(var));
        }
    }
    return f;
}

} // namespace detail

/// Fits a calibration from `sweep` (capture folders of a static target, read
/// by io::read_capture) and the target's distance along every pixel's ray
/// [m] (`target_depth_m`, W x H). Throws calibration_error when the sweep
/// cannot determine what the method fits (too few distinct phase steps, no
/// frequency offset, captures of another size, plan or layout than the
/// first, residuals far above the noise).
inline calibration calibrate(std::span<const capture> sweep, image_view<const float> target_depth_m,
                             const calibrate_options& options = {}) {
    if (sweep.empty()) throw calibration_error("calibrate: no sweep captures");
    const capture_meta& first = sweep.front().meta;
    calibration cal;
    cal.method = options.method;
    cal.plan = calibration_plan::of(first);
    cal.created_utc = options.created_utc.empty() ? detail::utc_now() : options.created_utc;
    require_size(target_depth_m, first.width, first.height, "calibrate: the target depth map");
    if (first.subframes.empty())
        throw calibration_error("calibrate: the captures have no subframes");

    std::vector<sweep_frame> frames;
    std::set<long long> phases;
    bool moving = false;
    for (std::size_t n = 0; n < sweep.size(); ++n) {
        const capture_meta& m = sweep[n].meta;
        const std::string why = calibration_mismatch(cal.plan, m);
        if (!why.empty())
            throw calibration_error("calibrate: sweep capture " + std::to_string(n) +
                                    " does not match the first: " + why);
        calibration_step step;
        step.frequency_offset_hz =
            m.subframes[0].sensor_frequency_hz - first.subframes[0].sensor_frequency_hz;
        step.phase_offset_rad =
            detail::wrap_turn(m.subframes[0].phase_rad - first.subframes[0].phase_rad);
        if (step.frequency_offset_hz == 0.0)
            phases.insert(std::llround(step.phase_offset_rad * 1e6) % std::llround(two_pi * 1e6));
        else
            moving = true;
        frames.push_back(detail::sweep_frame_of(sweep[n], step));
        cal.steps.push_back(step);
    }
    if (phases.size() < 3)
        throw calibration_error(
            "calibrate: the sweep has " + std::to_string(phases.size()) +
            " distinct phase offset(s) without a frequency offset; at least 3 are needed to "
            "separate the pixels' phase from their light (sweep e.g. phases=8)");
    if (!moving)
        throw calibration_error(
            "calibrate: the sweep has no frequency offset, so nothing measures the rig's Doppler "
            "response; add captures with the sensor frequency offset by a few hertz (e.g. "
            "frequency_offsets_hz=0,4,-4)");

    if (options.method == calibration_method::rig_model) {
        rig_model_options ro;
        ro.harmonics = options.harmonics;
        rig_model_fit fit = fit_rig_model(frames, target_depth_m, ro);
        cal.rig = fit.parameters;
        cal.fixed_pattern_rad = std::move(fit.fixed_pattern_rad);
        cal.residuals = std::move(fit.residuals);
    } else {
        paper_fit fit = fit_paper_calibration(frames, target_depth_m, options.polynomial_degree);
        cal.paper = std::move(fit.parameters);
        cal.fixed_pattern_rad = std::move(fit.fixed_pattern_rad);
        cal.residuals = std::move(fit.residuals);
        // its own residuals per step: the polynomial's error is systematic, not noise
        for (std::size_t n = 0; n < cal.steps.size() && n < fit.steps.size(); ++n) {
            const calibration_step offsets = cal.steps[n];
            cal.steps[n] = fit.steps[n];
            cal.steps[n].phase_offset_rad = offsets.phase_offset_rad;
            cal.steps[n].frequency_offset_hz = offsets.frequency_offset_hz;
        }
        return cal;
    }

    // Is the target static, and does the model describe the rig?
    const double nrms = cal.residuals.normalised_rms;
    if (std::isfinite(nrms) && nrms > options.max_normalised_rms)
        throw calibration_error(
            "calibrate: the calibrated model leaves the sweep's readings " + std::to_string(nrms) +
            " noise sigmas (RMS) from their prediction, above the limit of " +
            std::to_string(options.max_normalised_rms) +
            ": the target moved during the sweep, its distance is not what was given, or the rig "
            "has more harmonics than fitted (--harmonics)");
    if (!std::isfinite(nrms) && first.noise_free) {
        double s2 = 0.0;
        std::size_t n = 0;
        for (const auto& f : frames)
            for (const auto& v : f.values)
                for (float y : v.pixels)
                    if (std::isfinite(y)) {
                        s2 += static_cast<double>(y) * y;
                        ++n;
                    }
        const double rel = n ? cal.residuals.rms_e / std::sqrt(s2 / static_cast<double>(n)) : 0.0;
        if (rel > 1e-3)
            throw calibration_error("calibrate: the noise-free sweep's readings differ from the "
                                    "calibrated model by " +
                                    std::to_string(rel * 100) +
                                    " % of their RMS: the target moved, its distance is not what "
                                    "was given, or the rig has more harmonics than fitted");
    }

    // residuals of every step, reconstructed with and without the calibration
    const double range = speed_of_light / (2.0 * first.illumination_hz);
    for (std::size_t n = 0; options.step_residuals && n < sweep.size(); ++n) {
        calibration_step& st = cal.steps[n];
        reconstruct_options with;
        with.threads = options.threads;
        with.calibration = &cal;
        const reconstruction r = reconstruct(sweep[n], with);
        capture nominal = sweep[n];
        nominal.meta.subframes = first.subframes;
        reconstruct_options without;
        without.threads = options.threads;
        const reconstruction u = reconstruct(nominal, without);
        // what the uncalibrated reconstruction should see: the emulated depth and velocity
        const double v_emulated =
            -speed_of_light * st.frequency_offset_hz / (2.0 * first.illumination_hz);
        const double d_emulated =
            st.phase_offset_rad * speed_of_light / (2.0 * two_pi * first.illumination_hz);
        double sd = 0, sv = 0, ud = 0, uv = 0;
        std::size_t cnt = 0;
        auto wrapped = [&](double e) { return e - range * std::nearbyint(e / range); };
        for (std::size_t i = 0; i < r.depth_m.pixels.size(); ++i) {
            const double d = target_depth_m(static_cast<int>(i % first.width),
                                            static_cast<int>(i / first.width));
            if (!std::isfinite(r.depth_m.pixels[i]) || !std::isfinite(u.depth_m.pixels[i]))
                continue;
            sd += std::pow(wrapped(r.depth_m.pixels[i] - d), 2);
            sv += std::pow(r.velocity_mps.pixels[i], 2);
            ud += std::pow(wrapped(u.depth_m.pixels[i] - d - d_emulated), 2);
            uv += std::pow(u.velocity_mps.pixels[i] - v_emulated, 2);
            ++cnt;
        }
        const double nan = std::numeric_limits<double>::quiet_NaN();
        st.depth_rms_m = cnt ? std::sqrt(sd / cnt) : nan;
        st.velocity_rms_mps = cnt ? std::sqrt(sv / cnt) : nan;
        st.uncalibrated_depth_rms_m = cnt ? std::sqrt(ud / cnt) : nan;
        st.uncalibrated_velocity_rms_mps = cnt ? std::sqrt(uv / cnt) : nan;
    }
    return cal;
}

} // namespace dtof
