#pragma once
// Orthogonality of a heterodyne subframe (model.md, "Orthogonal frequency
// design"): with f_g = k / T and f_h = l / T, the product term of sensor
// harmonic m and illumination harmonic n has frequency 2 pi (m l - n k) / T and
// integrates to zero over T unless m l == n k; the DC level integrates to zero
// against the zero-mean reference. So a static scene reads exactly zero.
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "correlation.hpp"
#include "plan.hpp"
#include "signal.hpp"

namespace dtof {

struct orthogonality_report {
    bool orthogonal = true;
    std::size_t sensor_harmonic = 0;       ///< first offending m (0 when orthogonal)
    std::size_t illumination_harmonic = 0; ///< first offending n
};

/// Exact check of a plan with given signal models; usable in constant expressions.
template <periodic_signal Sensor, periodic_signal Illumination>
constexpr orthogonality_report check_orthogonality(const frequency_plan& plan, const Sensor& sensor,
                                                   const Illumination& illumination) {
    if (plan.k == plan.l) return {false, 1, 1};
    for (std::size_t m = 1; m <= sensor.harmonic_count(); ++m) {
        if (sensor.amplitude(m) == 0.0) continue;
        for (std::size_t n = 1; n <= illumination.harmonic_count(); ++n) {
            if (illumination.amplitude(n) == 0.0) continue;
            if (static_cast<std::int64_t>(m) * plan.l == static_cast<std::int64_t>(n) * plan.k)
                return {false, m, n};
        }
    }
    return {};
}

/// Numerical check for arbitrary frequencies and exposure: the largest static
/// scene reading over a sweep of depths (and with ambient light `ambient`
/// relative to the amplitude), relative to the homodyne fundamental a c_1 g_1 T / 2.
/// Orthogonal designs give ~1e-12; an exposure off by eps gives ~eps.
template <periodic_signal Sensor, periodic_signal Illumination>
double static_leakage(const Sensor& sensor, const Illumination& illumination, double sensor_hz,
                      double illumination_hz, double exposure_s, double start_s = 0.0, double ambient = 1.0,
                      int depth_steps = 16) {
    const double scale = 0.5 * exposure_s * sensor.amplitude(1) * illumination.amplitude(1);
    double worst = 0.0;
    const double wavelength = speed_of_light / illumination_hz;
    for (int i = 0; i < depth_steps; ++i) {
        const double d = wavelength * (static_cast<double>(i) + 0.25) / static_cast<double>(depth_steps);
        const auto s = received_light::colocated(1.0, ambient, d, 0.0, start_s);
        const exposure_window w{sensor_hz, 0.0, start_s, exposure_s};
        worst = std::max(worst, std::fabs(correlate(sensor, illumination, illumination_hz, w, s)));
    }
    return worst / scale;
}

} // namespace dtof
