#pragma once
// The quadrature velocity estimator (model.md, "Better than the paper"):
// heterodyne and homodyne at psi = 0 and pi/2 form the phasors
// H = h_0 - i h_90 and M = m_0 - i m_90 with H = r M, so the least-squares
// ratio r = Re(H conj(M)) / |M|^2 uses the full amplitude at every depth,
// where h / m loses it at the zero crossings of cos(X).
//
// Exactly (see ratio.hpp for S_N and the timing condition),
//   H ~ (-1)^q [S_q(-y) e^{i phi} + S_{k+l}(y) e^{-i phi}],  M ~ sinc(y) e^{i phi} + S_{2k}(y)
//   e^{-i phi},
// so the sum-frequency terms make r depend on the phase at the 1 / (k + l)
// level; the inversion below removes that with the phase of M.
#include <cmath>
#include <complex>
#include <limits>

#include "../core/correlation.hpp"
#include "ratio.hpp"

namespace dtof {

/// Re(H conj M) / |M|^2, NaN when |M| = 0.
constexpr double quadrature_ratio(double h0, double h90, double m0, double m90) {
    const double mm = m0 * m0 + m90 * m90;
    if (mm == 0.0) return std::numeric_limits<double>::quiet_NaN();
    return (h0 * m0 + h90 * m90) / mm;
}

/// The noise-free quadrature ratio at y = dw T / 2 and midpoint phase phi.
inline double quadrature_ratio_model(const frequency_plan& plan, double y, double phi) {
    // S_N(z) = sin(pi N + z) / (pi N + z) for integer N, zero crossings exact
    auto S = [](double N, double z) { return detail::window_gain(N, z, 1.0); };
    const double q = static_cast<double>(plan.l - plan.k);
    const std::complex<double> e(std::cos(phi), std::sin(phi));
    const double sign = std::fmod(std::fabs(q), 2.0) == 1.0 ? -1.0 : 1.0;
    const std::complex<double> H =
        sign * (S(q, -y) * e + S(static_cast<double>(plan.k + plan.l), y) * std::conj(e));
    const std::complex<double> M =
        sinc(y) * e + S(2.0 * static_cast<double>(plan.k), y) * std::conj(e);
    return (H * std::conj(M)).real() / std::norm(M);
}

/// Radial velocity [m/s] from the four quadrature subframes (simultaneous, or
/// at one start time each pair), exact inversion including sum-frequency terms.
inline double quadrature_velocity(const frequency_plan& plan, double h0, double h90, double m0,
                                  double m90) {
    const double r = quadrature_ratio(h0, h90, m0, m90);
    if (!std::isfinite(r)) return std::numeric_limits<double>::quiet_NaN();
    const double phi = std::atan2(-m90, m0);
    const double half_T = 0.5 * plan.exposure_s();
    double dw = doppler_shift_of_ratio(plan, r);
    for (int i = 0; i < 3; ++i) {
        const double y = dw * half_T;
        // the model's ratio over its difference-term part is the correction factor
        const double diff_only = -dw / (plan.beat_rad_s() - dw);
        if (diff_only == 0.0) break; // r = 0: no correction to make
        const double factor = quadrature_ratio_model(plan, y, phi) / diff_only;
        dw = doppler_shift_of_ratio(plan, r / factor);
    }
    return plan.velocity_of_shift(dw);
}

} // namespace dtof
