#pragma once
// The quadrature velocity estimator (model.md, "Better than the paper"):
// heterodyne and homodyne at psi = 0 and pi/2 form the phasors
// H = h_0 - i h_90 and M = m_0 - i m_90 with H = r M, so the least-squares
// ratio r = Re(H conj(M)) / |M|^2 uses the full amplitude at every depth,
// where h / m loses it at the zero crossings of cos(X).
#include <limits>

#include "ratio.hpp"

namespace dtof {

/// Re(H conj M) / |M|^2, NaN when |M| = 0.
constexpr double quadrature_ratio(double h0, double h90, double m0, double m90) {
    const double mm = m0 * m0 + m90 * m90;
    if (mm == 0.0) return std::numeric_limits<double>::quiet_NaN();
    return (h0 * m0 + h90 * m90) / mm;
}

/// Radial velocity [m/s] from the four quadrature subframes, exact inversion.
constexpr double quadrature_velocity(const frequency_plan& plan, double h0, double h90, double m0,
                                     double m90) {
    return velocity_of_ratio(plan, quadrature_ratio(h0, h90, m0, m90));
}

} // namespace dtof
