#pragma once
// The paper's approximate image formation, kept beside the exact model for
// comparison (Heide et al. 2015, Eq. 8, 9 and 14). Expressed in dtof's
// conventions (model.md): phi = w_g L / c >= 0, velocity towards the camera
// positive. The approximations: only the low-frequency product term, no
// sinc(dw T / 2) loss, the phase taken at the time t' instead of the
// exposure's midpoint, and the linear ratio r = -dw / D.
#include <cmath>

#include "../core/constants.hpp"
#include "../core/plan.hpp"
#include "../estimate/ratio.hpp"

namespace dtof::paper {

/// Eq. 8 as printed: dw = -(v / c) w_g. It drops the round trip's factor 2 and
/// its sign disagrees with the paper's own Figure 1; dtof uses 2 v w_g / c.
constexpr double doppler_shift_eq8(double v_mps, double illumination_hz) {
    return -(v_mps / speed_of_light) * two_pi * illumination_hz;
}

/// Eq. 9 integrated over the exposure: homodyne measurement
/// (a T / 2) cos(psi + phi - dw t') for a pixel of phase phi at t' = 0.
inline double homodyne_eq9(double amplitude, double exposure_s, double psi, double phi, double dw,
                           double t_prime) {
    return 0.5 * amplitude * exposure_s * std::cos(psi + phi - dw * t_prime);
}

/// Eq. 14's final form: the heterodyne measurement is r times the homodyne one
/// with r = -dw / D, D = 2 pi (l - k) / T.
inline double heterodyne_eq14(const frequency_plan& plan, double amplitude, double psi, double phi,
                              double dw, double t_prime) {
    return -dw / plan.beat_rad_s() *
           homodyne_eq9(amplitude, plan.exposure_s(), psi, phi, dw, t_prime);
}

/// Velocity [m/s] from a ratio by the paper's linear formula, with dtof's
/// round-trip factor and sign: dw = -r D, v = c dw / (2 w_g).
constexpr double linear_velocity(const frequency_plan& plan, double ratio) {
    return linear_velocity_of_ratio(plan, ratio);
}

} // namespace dtof::paper
