#pragma once
// Homodyne quadrature to phase, depth and amplitude (model.md, "Depth,
// amplitude and velocity-corrected depth"). With m_0 ~ A cos(phibar) and
// m_90 ~ -A sin(phibar), phibar is the phase at the exposure's midpoint; it
// drifts by -dw per second, so a known Doppler shift moves it to any time.
#include <cmath>

#include "../core/correlation.hpp"
#include "../core/plan.hpp"

namespace dtof {

/// Wraps an angle into [0, 2 pi).
inline double wrap_phase(double phi) {
    double r = std::fmod(phi, two_pi);
    if (r < 0) r += two_pi;
    return r >= two_pi ? 0.0 : r;
}

struct quadrature_phase {
    double phase_rad = 0.0; ///< phase at the midpoint of the homodyne exposures, [0, 2 pi)
    double magnitude = 0.0; ///< hypot(m_0, m_90), the measured (sinc-attenuated) amplitude
};

/// phibar = atan2(-m_90, m_0), A = hypot(m_0, m_90). Both zero gives phase 0
/// and magnitude 0 (std::atan2(0, 0) is 0; callers mark such pixels invalid).
inline quadrature_phase homodyne_phase(double m0, double m90) {
    if (m0 == 0.0 && m90 == 0.0) return {0.0, 0.0};
    return {wrap_phase(std::atan2(-m90, m0)), std::hypot(m0, m90)};
}

/// Depth [m] of a phase (co-located source): d = c phi / (2 w_g), in [0, c / (2 f_g)).
constexpr double depth_of_phase(const frequency_plan& plan, double phi) {
    return speed_of_light * phi / (2.0 * plan.illumination_rad_s());
}

/// Phase of a depth (co-located source), not wrapped.
constexpr double phase_of_depth(const frequency_plan& plan, double depth_m) {
    return 2.0 * plan.illumination_rad_s() * depth_m / speed_of_light;
}

/// The phase at t_ref given the midpoint phase and the Doppler shift dw [rad/s]:
/// phi(t_ref) = phibar + dw (t_mid - t_ref), wrapped.
inline double phase_at(double phibar, double dw, double t_mid, double t_ref) {
    return wrap_phase(phibar + dw * (t_mid - t_ref));
}

/// Velocity-corrected depth [m] at t_ref.
inline double corrected_depth(const frequency_plan& plan, double phibar, double dw, double t_mid,
                              double t_ref) {
    return depth_of_phase(plan, phase_at(phibar, dw, t_mid, t_ref));
}

/// The true amplitude a from the measured magnitude: divide by T sinc(dw T / 2) / 2.
inline double amplitude_of_magnitude(const frequency_plan& plan, double magnitude, double dw) {
    const double T = plan.exposure_s();
    return magnitude / (0.5 * T * sinc(0.5 * dw * T));
}

} // namespace dtof
