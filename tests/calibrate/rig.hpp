#pragma once
// A simulated rig for the calibration tests: the exact forward model with an
// exposure of T (1 + eps), the four subframes (heterodyne and homodyne at
// psi = 0 and pi/2) captured at the same start time, and Gaussian read noise.
#include <cmath>
#include <cstdint>
#include <random>

#include <dtof/estimate/phase.hpp>
#include <dtof/model/forward.hpp>

namespace rig {

using namespace dtof;

/// Standard normal variates from the standard-fixed mt19937_64 (Box-Muller,
/// coded here so every standard library draws the same numbers).
class gaussian {
  public:
    explicit gaussian(std::uint64_t seed) : engine_(seed) {}
    double operator()() {
        const double u1 = (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53;
        const double u2 = (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53;
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(two_pi * u2);
    }
    double uniform(double lo, double hi) {
        return lo + (hi - lo) * (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53;
    }

  private:
    std::mt19937_64 engine_;
};

struct readings {
    double h0 = 0, h90 = 0, m0 = 0, m90 = 0;
};

template <periodic_signal Sensor, periodic_signal Illumination>
struct camera {
    frequency_plan plan;
    measurement_model<Sensor, Illumination> model;
    double eps = 0.0;              ///< exposure T (1 + eps)
    double start_s = 0.0;          ///< all four subframes start here
    double sensor_delay_rad = 0.0; ///< a pixel's extra modulation phase (fixed pattern)

    camera(const frequency_plan& p, Sensor s, Illumination g, double exposure_error = 0.0)
        : plan(p), model{p.illumination_hz(), p.exposure_s(), s, g, 2e5 / p.exposure_s()},
          eps(exposure_error) {}

    exposure_window window(double f, double psi) const {
        return {f, psi + sensor_delay_rad, start_s, plan.exposure_s() * (1.0 + eps)};
    }
    readings read(const received_light& s) const {
        return {model.difference(window(plan.heterodyne_hz(), 0.0), s),
                model.difference(window(plan.heterodyne_hz(), pi / 2), s),
                model.difference(window(plan.illumination_hz(), 0.0), s),
                model.difference(window(plan.illumination_hz(), pi / 2), s)};
    }
    /// A static target at distance d with the generator's illumination phase
    /// advanced by theta: a delay of the waveform, i.e. theta / w_g seconds,
    /// i.e. an extra optical path c theta / w_g.
    received_light swept_target(double distance_m, double theta_rad, double amplitude = 1.0,
                                double ambient = 0.5) const {
        auto s = received_light::colocated(amplitude, ambient, distance_m, 0.0);
        s.path_length_m += speed_of_light * theta_rad / plan.illumination_rad_s();
        return s;
    }
    /// The true phase of such a target.
    double true_phase(double distance_m, double theta_rad) const {
        return wrap_phase(phase_of_depth(plan, distance_m) + theta_rad);
    }
};

template <class S, class I>
camera(const frequency_plan&, S, I, double) -> camera<S, I>;

/// Adds Gaussian noise of std `sigma` to every reading.
inline readings noisy(readings r, double sigma, gaussian& g) {
    r.h0 += sigma * g();
    r.h90 += sigma * g();
    r.m0 += sigma * g();
    r.m90 += sigma * g();
    return r;
}

} // namespace rig
