#pragma once
// The exact correlation integral of a sensor reference with a received,
// Doppler-shifted signal over one exposure (model.md, "Exact forward model"):
//
//     i = integral_{t0}^{t0+T} f(t) s(t) dt,   s(t) = a g(t - L(t)/c) + b,
//
// with L(t) linear over the exposure. Every product of cosines is split into
// its difference and sum terms, and each is integrated in the cancellation-free
// midpoint form T sinc(W T / 2) cos(W t_mid + alpha). Phases are reduced
// exactly: f t is split into whole and fractional cycles with an error-free
// product before any multiplication by 2 pi.
#include <cmath>
#include <cstddef>

#include "constants.hpp"
#include "signal.hpp"

namespace dtof {

/// sin(x) / x, with sinc(0) = 1 and no loss of precision near 0.
inline double sinc(double x) {
    const double x2 = x * x;
    if (x2 < 1e-8) return 1.0 - x2 / 6.0 * (1.0 - x2 / 20.0);
    return std::sin(x) / x;
}

namespace detail {

/// The exact value of a * b as an unevaluated sum hi + lo.
struct two_term {
    double hi, lo;
};
inline two_term exact_product(double a, double b) {
    const double hi = a * b;
    return {hi, std::fma(a, b, -hi)};
}

/// Fractional part of a * b in [0, 1), exact to about one ulp of 1 for any
/// magnitude of a * b below 2^52.
inline double fractional_cycles(double a, double b) {
    const two_term p = exact_product(a, b);
    double r = (p.hi - std::floor(p.hi)) + p.lo;
    return r - std::floor(r);
}

/// Fractional part of x in [0, 1).
inline double frac(double x) { return x - std::floor(x); }

/// m * f1 - n * f2 without cancellation error (exact products, then Sterbenz).
inline double scaled_difference(double m, double f1, double n, double f2) {
    const two_term a = exact_product(m, f1), b = exact_product(n, f2);
    return (a.hi - b.hi) + (a.lo - b.lo);
}

/// T sinc(x) with x = pi * cycles + extra, where `cycles` may be near an
/// integer n: sin(pi n + e) = (-1)^n sin(e) keeps the zero crossing exact.
inline double window_gain(double cycles, double extra, double T) {
    const double x = pi * cycles + extra;
    if (x * x < 1e-8) return T * sinc(x);
    const double n = std::nearbyint(cycles);
    const double e = pi * (cycles - n) + extra;
    const double s = std::fmod(std::fabs(n), 2.0) == 1.0 ? -std::sin(e) : std::sin(e);
    return T * s / x;
}

} // namespace detail

/// The integral of cos(W t + alpha) over [t0, t0 + T], given W and the phase at
/// the window's midpoint, phase_mid = W (t0 + T/2) + alpha.
inline double cosine_window_integral(double W, double phase_mid, double T) {
    return T * sinc(0.5 * W * T) * std::cos(phase_mid);
}

/// One exposure of one subframe: the sensor reference cos(m (2 pi f t + psi) + eta_m)
/// integrated over [start, start + exposure].
struct exposure_window {
    double sensor_frequency_hz = 0.0;
    double phase_rad = 0.0;
    double start_s = 0.0;
    double exposure_s = 0.0;
    constexpr double midpoint_s() const { return start_s + 0.5 * exposure_s; }
};

/// What one pixel receives: amplitude a, ambient b, and the optical path
/// length L(t) = path_length_m + path_rate_mps (t - at_s), linear in time.
/// For a source co-located with the camera L = 2 d and L' = -2 v (v towards
/// the camera positive).
struct received_light {
    double amplitude = 1.0;
    double ambient = 0.0;
    double path_length_m = 0.0;
    double path_rate_mps = 0.0;
    double at_s = 0.0;

    static constexpr received_light colocated(double amplitude, double ambient, double distance_m,
                                              double velocity_mps, double at_s = 0.0) {
        return {amplitude, ambient, 2.0 * distance_m, -2.0 * velocity_mps, at_s};
    }
    constexpr double path_length_at(double t) const { return path_length_m + path_rate_mps * (t - at_s); }
};

/// integral_{t0}^{t0+T} f(t) s(t) dt, every product term included (the sum
/// frequencies too). Sensor DC is ignored: a reference is zero-mean by definition.
template <periodic_signal Sensor, periodic_signal Illumination>
double correlate(const Sensor& sensor, const Illumination& illumination, double illumination_hz,
                 const exposure_window& w, const received_light& s) {
    const double T = w.exposure_s;
    const double t_mid = w.midpoint_s();
    const double f_j = w.sensor_frequency_hz;
    const double f_g = illumination_hz;
    const double rate = s.path_rate_mps / speed_of_light; // L'/c
    // Received fundamental phase at t_mid, in cycles: f_g (t_mid - L(t_mid)/c).
    const double rx_cycles =
        detail::frac(detail::fractional_cycles(f_g, t_mid) -
                     detail::fractional_cycles(f_g, s.path_length_at(t_mid) / speed_of_light));
    const double sensor_cycles = detail::fractional_cycles(f_j, t_mid);
    const double dc_level = s.amplitude * illumination.dc() + s.ambient;

    double total = 0.0;
    for (std::size_t m = 1; m <= sensor.harmonic_count(); ++m) {
        const double c_m = sensor.amplitude(m);
        if (c_m == 0.0) continue;
        const double md = static_cast<double>(m);
        const double a_mid = two_pi * detail::frac(md * sensor_cycles) + md * w.phase_rad + sensor.phase(m);
        // sensor harmonic against the constant part of s(t)
        if (dc_level != 0.0)
            total += dc_level * c_m * detail::window_gain(md * f_j * T, 0.0, T) * std::cos(a_mid);
        for (std::size_t n = 1; n <= illumination.harmonic_count(); ++n) {
            const double g_n = illumination.amplitude(n);
            if (g_n == 0.0) continue;
            const double nd = static_cast<double>(n);
            const double b_mid = two_pi * detail::frac(nd * rx_cycles) + illumination.phase(n);
            // Received harmonic n has angular frequency n w_g (1 - L'/c).
            const double shift_half = nd * pi * f_g * rate * T; // (n w_g L'/c) T / 2
            const double diff_cycles = detail::scaled_difference(md, f_j, nd, f_g) * T;
            const double sum_cycles = (md * f_j + nd * f_g) * T;
            const double k = 0.5 * s.amplitude * c_m * g_n;
            total += k * detail::window_gain(diff_cycles, shift_half, T) * std::cos(a_mid - b_mid);
            total += k * detail::window_gain(sum_cycles, -shift_half, T) * std::cos(a_mid + b_mid);
        }
    }
    return total;
}

/// integral_{t0}^{t0+T} s(t) dt: the light a pixel collects, A + B up to the
/// electrons-per-unit factor.
template <periodic_signal Illumination>
double received_integral(const Illumination& illumination, double illumination_hz,
                         const exposure_window& w, const received_light& s) {
    const double T = w.exposure_s;
    const double t_mid = w.midpoint_s();
    const double rate = s.path_rate_mps / speed_of_light;
    const double rx_cycles =
        detail::frac(detail::fractional_cycles(illumination_hz, t_mid) -
                     detail::fractional_cycles(illumination_hz, s.path_length_at(t_mid) / speed_of_light));
    double total = (s.amplitude * illumination.dc() + s.ambient) * T;
    for (std::size_t n = 1; n <= illumination.harmonic_count(); ++n) {
        const double g_n = illumination.amplitude(n);
        if (g_n == 0.0) continue;
        const double nd = static_cast<double>(n);
        const double b_mid = two_pi * detail::frac(nd * rx_cycles) + illumination.phase(n);
        const double cycles = nd * illumination_hz * (1.0 - rate) * T;
        total += s.amplitude * g_n * detail::window_gain(cycles, 0.0, T) * std::cos(b_mid);
    }
    return total;
}

} // namespace dtof
