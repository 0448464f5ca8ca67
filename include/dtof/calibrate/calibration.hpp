#pragma once
// A rig's calibration (docs/calibration.md): what a sweep of a static target
// determined, and the captures it belongs to. Written and read as a folder by
// dtof::io (io/calibration.hpp), fitted by dtof::calibrate
// (calibrate/calibrate_sweep.hpp), applied by dtof::reconstruct through
// reconstruct_options::calibration.
//
// Two methods:
//   - rig_model: the rig's correlation harmonics (illumination times sensor,
//     harmonic by harmonic), the exposure it really integrates and each
//     pixel's fixed-pattern phase. The reconstruction fits the exact forward
//     model with them, so the static leak, the phase response (wiggling) and
//     the Doppler response of the harmonics are all modelled rather than
//     corrected after the fact; the fixed pattern is removed from the depth.
//   - paper: the paper's Sec. 5: a static heterodyne offset table per
//     heterodyne subframe, subtracted from the raw readings before
//     estimating; a 5th-order phase polynomial per pixel (measured -> true)
//     and a Doppler gain per pixel (true / measured velocity), applied after.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/capture.hpp"
#include "../core/view.hpp"
#include "error.hpp"

namespace dtof {

enum class calibration_method {
    rig_model, ///< the rig's harmonics, exposure and fixed pattern, used by the model fit
    paper,     ///< static offset tables, per-pixel phase polynomial and Doppler gain
};

inline const char* to_string(calibration_method m) {
    return m == calibration_method::rig_model ? "rig_model" : "paper";
}

/// What a calibration belongs to: the sensor, its layout and the plan of the
/// sweep's first capture, as the generator was programmed for it.
struct calibration_plan {
    int width = 0;
    int height = 0;
    std::string layout;
    double illumination_hz = 0.0;
    double exposure_s = 0.0; ///< as programmed
    double reference_time_s = 0.0;
    std::vector<subframe> subframes;

    static calibration_plan of(const capture_meta& m) {
        return {m.width,      m.height,           m.layout,   m.illumination_hz,
                m.exposure_s, m.reference_time_s, m.subframes};
    }
};

/// One sweep step as found in its capture: the offsets of every subframe's
/// sensor phase and frequency against the sweep's first capture.
struct calibration_step {
    double phase_offset_rad = 0.0;
    double frequency_offset_hz = 0.0;
    /// Reconstructed with the calibration, against the static target: RMS over
    /// the pixels the calibration covers.
    double depth_rms_m = 0.0;
    double velocity_rms_mps = 0.0;
    /// Reconstructed without it, on the same pixels.
    double uncalibrated_depth_rms_m = 0.0;
    double uncalibrated_velocity_rms_mps = 0.0;
};

/// The sweep's fit: how well the calibration explains the readings.
struct calibration_residuals {
    /// RMS of (reading - prediction) / sigma over every used reading: ~1 when
    /// the calibration explains the sweep to its noise (NaN without a noise model).
    double normalised_rms = 0.0;
    double rms_e = 0.0;          ///< RMS of reading - prediction [electrons]
    std::size_t readings = 0;    ///< readings used
    std::size_t pixels = 0;      ///< pixels calibrated
    image_buffer<float> rms_map; ///< per pixel RMS of (reading - prediction) [electrons]
};

/// The rig's physics as the rig_model method determines it.
struct rig_model_parameters {
    /// The correlation of illumination and sensor, harmonic by harmonic:
    /// coefficient k - 1 is (amplitude, phase) of g_k c_k relative to the
    /// fundamental's, so the first is (1, 0). The reconstruction's model fit gives
    /// both signals amplitudes sqrt|A_k| (the sensor the phase): the products are A_k.
    std::vector<harmonic> correlation_harmonics{{1.0, 0.0}};
    double exposure_s = 0.0; ///< the exposure the rig really integrates [s]
    /// The static offset: harmonic k of the sensor reference integrated
    /// against the light's constant part, which does not vanish when the
    /// exposure is not a whole number of reference periods (about
    /// 1 / (2 pi f T) ~ 1e-5 of the signal: centimetres per second of
    /// velocity). Coefficient k - 1 is (amplitude, phase) per unit homodyne
    /// magnitude hypot(m_0, m_90): subframe j's offset is
    ///     hypot(m_0, m_90) sum_k Re{ sigma_k W_k(j) },
    /// W_k(j) the window integral of e^{i k (2 pi f_j t + psi_j)} over the exposure.
    /// Subtracted from the raw readings before estimating.
    std::vector<harmonic> reference_leak;
};

/// The paper's tables (Sec. 5).
struct paper_parameters {
    /// Per heterodyne subframe (index into calibration_plan::subframes): the
    /// static heterodyne reading per unit homodyne magnitude, o(phi), tabulated
    /// over the raw measured phase phi in [0, 2 pi) (static_offset.hpp).
    struct static_table {
        int subframe = 0;
        std::vector<double> per_magnitude;
    };
    std::vector<static_table> static_offsets;
    /// Per pixel: true phase = sum_i c_i phi^i over [0, 2 pi), degree + 1
    /// coefficient planes [degree + 1, H, W].
    plane_stack<float> phase_polynomial;
    /// Per pixel: true velocity = gain * measured velocity.
    image_buffer<float> doppler_gain;
};

struct calibration {
    int version = 1;
    calibration_method method = calibration_method::rig_model;
    calibration_plan plan;
    std::string created_utc; ///< ISO 8601, e.g. "2026-12-15T08:00:00Z"
    /// Each pixel's fixed-pattern phase delta_p [rad of the fundamental]: the
    /// pixel reads its phase delta_p late (its depth delta_p c / (4 pi f_g)
    /// too far) beyond what the model explains; NaN where the sweep could not
    /// calibrate the pixel.
    image_buffer<float> fixed_pattern_rad;
    rig_model_parameters rig;
    paper_parameters paper;
    std::vector<calibration_step> steps;
    calibration_residuals residuals;
};

/// One sweep capture, demultiplexed: every subframe's A - B [electrons], where
/// it is valid, and its noise variance [electrons^2] (empty without a noise model).
struct sweep_frame {
    capture_meta meta; ///< as programmed: the sweep's offsets included
    calibration_step step;
    std::vector<image_buffer<float>> values;
    std::vector<image_buffer<std::uint8_t>> valid;
    std::vector<image_buffer<float>> variance;
};

namespace detail {
inline double wrap_turn(double x) {
    const double two_pi = 6.283185307179586476925286766559;
    return x - two_pi * std::floor(x / two_pi);
}
} // namespace detail

/// Why `meta` cannot be reconstructed with a calibration for `plan` (empty if
/// it can): another sensor size, layout, illumination frequency, exposure,
/// subframe count, arrangement or timing, or subframes whose sensor
/// frequencies or phases differ from the calibration's by more than one
/// common offset (a sweep step). A rig's harmonics, exposure error and fixed
/// pattern belong to those; a common phase or small frequency offset does not
/// change them.
inline std::string calibration_mismatch(const calibration_plan& plan, const capture_meta& meta) {
    auto num = [](double v) {
        std::string s = std::to_string(v);
        return s;
    };
    if (meta.width != plan.width || meta.height != plan.height)
        return "the capture is " + std::to_string(meta.width) + " x " +
               std::to_string(meta.height) + " pixels, the calibration " +
               std::to_string(plan.width) + " x " + std::to_string(plan.height);
    if (meta.layout != plan.layout)
        return "the capture's layout is \"" + meta.layout + "\", the calibration's \"" +
               plan.layout + "\"";
    if (meta.illumination_hz != plan.illumination_hz)
        return "the capture's illumination is " + num(meta.illumination_hz) +
               " Hz, the calibration's " + num(plan.illumination_hz) + " Hz";
    if (std::fabs(meta.exposure_s - plan.exposure_s) > 1e-12 * plan.exposure_s)
        return "the capture's exposure is " + num(meta.exposure_s) + " s, the calibration's " +
               num(plan.exposure_s) + " s";
    if (meta.subframes.size() != plan.subframes.size())
        return "the capture has " + std::to_string(meta.subframes.size()) +
               " subframes, the calibration " + std::to_string(plan.subframes.size());
    if (meta.subframes.empty()) return "";
    const double df = meta.subframes[0].sensor_frequency_hz - plan.subframes[0].sensor_frequency_hz;
    const double dphi = meta.subframes[0].phase_rad - plan.subframes[0].phase_rad;
    for (std::size_t j = 0; j < plan.subframes.size(); ++j) {
        const subframe& a = meta.subframes[j];
        const subframe& b = plan.subframes[j];
        const std::string which = "subframe " + std::to_string(j) + ": ";
        if (a.plane != b.plane || a.pixels != b.pixels || a.sensor != b.sensor)
            return which + "its plane, pixels or sensor differ from the calibration's";
        if (std::fabs(a.start_s - b.start_s) > 1e-9 * plan.exposure_s + 1e-15)
            return which + "starts at " + num(a.start_s) + " s, in the calibration at " +
                   num(b.start_s) + " s";
        if (std::fabs(a.sensor_frequency_hz - b.sensor_frequency_hz - df) > 1e-6)
            return which + "its sensor frequency " + num(a.sensor_frequency_hz) +
                   " Hz differs from the calibration's " + num(b.sensor_frequency_hz) +
                   " Hz by more than the common offset of subframe 0 (" + num(df) + " Hz)";
        const double e = detail::wrap_turn(a.phase_rad - b.phase_rad - dphi + 3.14159265358979) -
                         3.14159265358979;
        if (std::fabs(e) > 1e-9)
            return which + "its sensor phase " + num(a.phase_rad) +
                   " rad differs from the calibration's " + num(b.phase_rad) +
                   " rad by more than the common offset of subframe 0";
    }
    return "";
}

} // namespace dtof
