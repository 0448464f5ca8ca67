#pragma once
// Heterodyne / homodyne ratio to velocity (model.md, "The ratio and its exact
// inversion"). For sinusoidal signals, the same psi and start time, and a
// generator phase-synchronous with the exposure, r = h / m = -dw / (D - dw)
// exactly (up to the 2 w_g terms, ~1e-6 relative), independent of depth.
#include <limits>

#include "../core/plan.hpp"

namespace dtof {

/// h / m, or NaN when the homodyne measurement is zero (no signal, or the
/// pixel's phase puts it at a zero crossing: see quadrature.hpp).
constexpr double heterodyne_ratio(double heterodyne, double homodyne) {
    return homodyne == 0.0 ? std::numeric_limits<double>::quiet_NaN() : heterodyne / homodyne;
}

/// Exact inversion dw = -r D / (1 - r) [rad/s]. r = 1 is the pole dw -> infinity.
constexpr double doppler_shift_of_ratio(const frequency_plan& plan, double r) {
    return -r * plan.beat_rad_s() / (1.0 - r);
}

/// Radial velocity [m/s, towards the camera positive] from the ratio, exact.
constexpr double velocity_of_ratio(const frequency_plan& plan, double r) {
    return plan.velocity_of_shift(doppler_shift_of_ratio(plan, r));
}

/// The paper's linear formula dw = -r D (with dtof's round-trip factor and
/// sign); its relative error is |r| (3 % at 100 m/s, 30 MHz, 1.5 ms).
constexpr double linear_velocity_of_ratio(const frequency_plan& plan, double r) {
    return plan.velocity_of_shift(-r * plan.beat_rad_s());
}

} // namespace dtof
