#pragma once
// Expected two-bucket readings of one pixel for one subframe (model.md,
// "Exact forward model" and "Sensor noise"): bucket A integrates
// s(t) (1 + f(t)) / 2, bucket B s(t) (1 - f(t)) / 2, so A - B is the
// correlation integral and A + B the collected light.
#include "../core/correlation.hpp"
#include "../core/plan.hpp"

namespace dtof {

/// Expected bucket contents [electrons] of one pixel in one subframe.
struct bucket_reading {
    double a = 0.0; ///< bucket A
    double b = 0.0; ///< bucket B
    constexpr double difference() const { return a - b; }
    constexpr double sum() const { return a + b; }
};

/// The signals and clock shared by every subframe of a capture.
template <periodic_signal Sensor = sinusoid, periodic_signal Illumination = sinusoid>
struct measurement_model {
    double illumination_hz = 0.0;
    double exposure_s = 0.0;
    Sensor sensor{};
    Illumination illumination{};
    double electrons_per_unit = 1.0; ///< kappa: electrons per unit of the integral

    /// The window of a subframe at sensor frequency f, phase psi, start time t0.
    constexpr exposure_window window(double sensor_frequency_hz, double phase_rad, double start_s) const {
        return {sensor_frequency_hz, phase_rad, start_s, exposure_s};
    }
    /// A - B [electrons].
    double difference(const exposure_window& w, const received_light& s) const {
        return electrons_per_unit * correlate(sensor, illumination, illumination_hz, w, s);
    }
    /// Both buckets [electrons].
    bucket_reading buckets(const exposure_window& w, const received_light& s) const {
        const double d = difference(w, s);
        const double total = electrons_per_unit * received_integral(illumination, illumination_hz, w, s);
        return {0.5 * (total + d), 0.5 * (total - d)};
    }
};

/// The sinusoidal model of a plan: f_g from the plan, pure cosines, no DC.
inline measurement_model<> sinusoidal_model(const frequency_plan& plan, double electrons_per_unit = 1.0) {
    return {plan.illumination_hz(), plan.exposure_s(), sinusoid{}, sinusoid{}, electrons_per_unit};
}

} // namespace dtof
