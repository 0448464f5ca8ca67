#pragma once
// Heterodyne / homodyne ratio to velocity (model.md, "The ratio and its exact
// inversion"). Sinusoidal signals, the same psi and start time t_j, and a
// generator phase-synchronous with the exposure ((f_h - f_g) t_j integer):
//
//   difference terms only:  r = -dw / (D - dw),   dw = -r D / (1 - r)
//
// The sum-frequency terms (near 2 w_g) add a relative 1 / (k + l) to h, about
// 1.1e-5 at 30 MHz / 1.5 ms, far above the float noise of a measurement but
// not negligible against an exact reference. When 2 f_g t_mid is also an
// integer (start times on the illumination's half-period grid, e.g. multiples
// of T) and psi is 0 or pi/2, they keep r depth-independent:
//
//   r = (-1)^q [S_q(-y) +- S_{k+l}(y)] / [sinc(y) +- S_{2k}(y)],
//   S_N(y) = sin(pi N + y) / (pi N + y),  y = dw T / 2,  + for psi = 0, - for pi/2,
//
// which `velocity_of_ratio` inverts exactly.
#include <cmath>
#include <limits>

#include "../core/plan.hpp"

namespace dtof {

/// h / m, or NaN when the homodyne measurement is zero (no signal, or the
/// pixel's phase puts it at a zero crossing: see quadrature.hpp).
constexpr double heterodyne_ratio(double heterodyne, double homodyne) {
    return homodyne == 0.0 ? std::numeric_limits<double>::quiet_NaN() : heterodyne / homodyne;
}

/// Difference terms only: dw = -r D / (1 - r) [rad/s]. r = 1 is the pole.
constexpr double doppler_shift_of_ratio(const frequency_plan& plan, double r) {
    return -r * plan.beat_rad_s() / (1.0 - r);
}

/// Which homodyne/heterodyne phase the ratio was measured at.
enum class ratio_phase { psi_0, psi_90 };

/// The factor the sum-frequency terms multiply the difference-term ratio by,
/// at y = dw T / 2: (1 -+ eps_h) / (1 +- eps_m), eps_h = (pi q - y) / (pi (k + l) + y),
/// eps_m = y / (2 pi k + y); upper signs for psi = 0.
inline double sum_term_factor(const frequency_plan& plan, double y,
                              ratio_phase psi = ratio_phase::psi_0) {
    const double q = static_cast<double>(plan.l - plan.k);
    const double eps_h = (pi * q - y) / (pi * static_cast<double>(plan.k + plan.l) + y);
    const double eps_m = y / (two_pi * static_cast<double>(plan.k) + y);
    return psi == ratio_phase::psi_0 ? (1.0 - eps_h) / (1.0 + eps_m)
                                     : (1.0 + eps_h) / (1.0 - eps_m);
}

/// Exact Doppler shift [rad/s] of a ratio, sum-frequency terms included.
inline double exact_doppler_shift_of_ratio(const frequency_plan& plan, double r,
                                           ratio_phase psi = ratio_phase::psi_0) {
    const double half_T = 0.5 * plan.exposure_s();
    double dw = doppler_shift_of_ratio(plan, r);
    for (int i = 0; i < 3; ++i) // the factor varies by ~1e-6 over the range: converges at once
        dw = doppler_shift_of_ratio(plan, r / sum_term_factor(plan, dw * half_T, psi));
    return dw;
}

/// Radial velocity [m/s, towards the camera positive] from the ratio, exact.
inline double velocity_of_ratio(const frequency_plan& plan, double r,
                                ratio_phase psi = ratio_phase::psi_0) {
    return plan.velocity_of_shift(exact_doppler_shift_of_ratio(plan, r, psi));
}

/// The paper's linear formula dw = -r D (with dtof's round-trip factor and
/// sign); its relative error is |r| (3 % at 100 m/s, 30 MHz, 1.5 ms).
constexpr double linear_velocity_of_ratio(const frequency_plan& plan, double r) {
    return plan.velocity_of_shift(-r * plan.beat_rad_s());
}

} // namespace dtof
