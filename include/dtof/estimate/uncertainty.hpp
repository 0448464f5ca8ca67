#pragma once
// Per-pixel 1-sigma uncertainty of velocity and depth, for every estimator
// (model.md, "The physical limit"). The raw velocity map is noisy by nature and
// its precision varies from pixel to pixel (with the homodyne amplitude, the
// phase cos X for the plain ratio, and the input noise of each subframe), so
// downstream code (denoising, fusion, rejection) needs a sigma per pixel, not a
// global guess.
//
// Closed forms (ratio, linear, quadrature): the delta method, i.e. first-order
// propagation of independent Gaussian input noise through the estimator the
// library actually runs. With tau = t_mid - t_ref:
//
//   plain ratio   r = h0 / m0               dr = (dh0 - r dm0) / m0
//   quadrature    r = Re(H M*) / |M|^2      dr = (m0 dh0 + m90 dh90 + (h0 - 2 r m0) dm0
//                                                 + (h90 - 2 r m90) dm90) / |M|^2
//   exact         dw = -r D / (1 - r)       d(dw) = -D / (1 - r)^2 dr
//   linear        dw = -r D                 d(dw) = -D dr
//   phase         phibar = atan2(-m90, m0)  d(phibar) = (m90 dm0 - m0 dm90) / (m0^2 + m90^2)
//   depth         phi(t_ref) = phibar + tau dw,   d(phi) = d(phibar) + tau d(dw)
//
// and var = sum_j (d estimate / d x_j)^2 sigma_j^2. The depth gradient is summed
// before squaring, so the drift term tau d(dw) and its correlation with the
// phase error (both read m0 and m90) are included. (That correlation is
// proportional to r: dw sees m0 only through dr = -r dm0 / m0. It is below 1 %
// of the depth variance at 30 MHz / 1.5 ms, but it costs nothing to keep.)
// Velocity and depth are dw and phi divided by the same 2 w_g / c.
//
// The exact inversions (velocity_of_ratio, quadrature_velocity) differ from
// doppler_shift_of_ratio by the sum-frequency factor 1 + O(1 / (k + l)), whose
// derivative changes the sigma by ~1e-5 relative: one sigma serves both.
//
// Where the first-order model breaks:
// - Low SNR: the linearisation needs the noise small against the signal it
//   divides by (|m0| for the ratio, |M| for the quadrature and the phase).
//   Measured (velocity, 20 m/s, 1e5 trials): at |m| / sigma >= 20 the spread of the
//   estimate is within 2 % of the sigma at the truth; at 10 it is 7 % above
//   and the tails are heavier (99.9 % point at 3.9-4.8 sigma, not 3.3); at 5
//   the tails dominate (std 2.8-4.5x the sigma). Evaluated at the noisy
//   measurements, as it must be, the sigma itself fluctuates by a relative
//   O(sigma / |m|): z = error / sigma keeps a unit std even at 5 (the sigma
//   grows with the noise that shrank |m|), but its tails are not Gaussian, so
//   do not gate on a few sigma there.
// - Zero crossings of m0 (plain ratio only, cos X ~ 0): h0 / m0 is a ratio of
//   Gaussians with no finite variance once m0 can cross zero; the sigma grows
//   as 1 / |m0| and describes only the core. Use the quadrature estimator.
// - The ratio pole r -> 1 (|dw| -> infinity): d(dw)/dr = -D / (1 - r)^2
//   explodes, and noise that carries r across 1 flips the sign of the
//   estimate. r >= 1 gives +inf (the reconstruction rejects such pixels).
// - Depth wraps at c / (2 f_g): near 0 and the range the error is modular.
// - The linear formula's systematic error (relative |r|) is a bias, not noise:
//   its sigma describes the spread only.
//
// Model fit: the same propagation through the least-squares fit of pixel_fitter,
// evaluated at the estimate (see fit_sigma).
#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>

#include "../core/error.hpp"
#include "../core/plan.hpp"
#include "pixel_model.hpp"

namespace dtof {

/// 1-sigma of a pixel's estimates; +inf where the estimator gives no value
/// (zero signal, r >= 1, a singular fit, non-finite measurements).
struct estimate_sigma {
    double velocity_mps = std::numeric_limits<double>::infinity();
    double depth_m = std::numeric_limits<double>::infinity(); ///< at t_ref, co-located source
};

namespace detail {

/// A noise std must be finite and >= 0 (0: a noise-free input); NaN fails both.
/// Checked on every pixel, so the test is two compares and the message is built
/// only on the (cold) throw.
constexpr bool valid_noise_sigma(double s) {
    return s >= 0.0 && s <= std::numeric_limits<double>::max();
}
[[noreturn]] inline void throw_bad_noise_sigma(const char* who, const std::string& name, double s) {
    throw domain_error(std::string(who) + ": the noise std of " + name +
                       " must be finite and >= 0, got " + std::to_string(s));
}
template <std::size_t N>
void check_noise_sigma(const char* who, const std::array<double, N>& sigma,
                       const std::array<const char*, N>& names) {
    for (std::size_t j = 0; j < N; ++j)
        if (!valid_noise_sigma(sigma[j])) [[unlikely]]
            throw_bad_noise_sigma(who, names[j], sigma[j]);
}

/// Shared tail of the closed forms: with the gradients of r and phibar over the
/// N inputs, propagate through dw(r) and the drift correction.
template <std::size_t N>
estimate_sigma propagate_closed_form(const frequency_plan& plan, double dw_dr,
                                     const std::array<double, N>& dr,
                                     const std::array<double, N>& dphibar,
                                     const std::array<double, N>& sigma, double tau) {
    double var_dw = 0.0, var_phi = 0.0;
    for (std::size_t j = 0; j < N; ++j) {
        const double g_dw = dw_dr * dr[j];
        const double g_phi = dphibar[j] + tau * g_dw; // summed first: keeps the correlation
        var_dw += (g_dw * sigma[j]) * (g_dw * sigma[j]);
        var_phi += (g_phi * sigma[j]) * (g_phi * sigma[j]);
    }
    const double per_unit = 1.0 / plan.doppler_shift_per_mps(); // c / (2 w_g), dw and phi alike
    estimate_sigma out;
    // NaN only from inf * 0 in degenerate inputs: that is "undetermined" too
    if (!std::isnan(var_dw)) out.velocity_mps = std::sqrt(var_dw) * per_unit;
    if (!std::isnan(var_phi)) out.depth_m = std::sqrt(var_phi) * per_unit;
    return out;
}

[[noreturn]] inline void throw_bad_tau(const char* who, double tau) {
    throw domain_error(std::string(who) + ": t_mid - t_ref must be finite, got " +
                       std::to_string(tau));
}
inline void check_tau(const char* who, double tau) {
    if (!std::isfinite(tau)) [[unlikely]]
        throw_bad_tau(who, tau);
}

} // namespace detail

/// The plain ratio estimator of the reconstruction: r = h0 / m0, dw =
/// doppler_shift_of_ratio (or, `linear`, dw = -r D), depth = corrected_depth of
/// homodyne_phase(m0, m90) at t_ref. `sigma` is the noise std of (h0, m0, m90),
/// in the units of the measurements; `t_mid_minus_t_ref` [s] is the homodyne
/// midpoint minus the reference time.
inline estimate_sigma ratio_sigma(const frequency_plan& plan, double h0, double m0, double m90,
                                  std::array<double, 3> sigma, double t_mid_minus_t_ref,
                                  bool linear = false) {
    detail::check_noise_sigma<3>("ratio_sigma", sigma, {"h0", "m0", "m90"});
    detail::check_tau("ratio_sigma", t_mid_minus_t_ref);
    if (!std::isfinite(h0) || !std::isfinite(m0) || !std::isfinite(m90) || m0 == 0.0) return {};
    const double inv_m0 = 1.0 / m0;
    const double r = h0 * inv_m0;
    if (!linear && !(r < 1.0)) return {}; // at or beyond the pole
    const double D = plan.beat_rad_s();
    const double dw_dr = linear ? -D : -D / ((1.0 - r) * (1.0 - r));
    const double inv_mm = 1.0 / (m0 * m0 + m90 * m90);
    return detail::propagate_closed_form<3>(plan, dw_dr, {inv_m0, -r * inv_m0, 0.0},
                                            {0.0, m90 * inv_mm, -m0 * inv_mm}, sigma,
                                            t_mid_minus_t_ref);
}

/// The quadrature estimator: r = quadrature_ratio(h0, h90, m0, m90), dw =
/// doppler_shift_of_ratio (quadrature_velocity to 1e-5), depth as for the ratio.
/// `sigma` is the noise std of (h0, h90, m0, m90).
inline estimate_sigma quadrature_sigma(const frequency_plan& plan, double h0, double h90, double m0,
                                       double m90, std::array<double, 4> sigma,
                                       double t_mid_minus_t_ref) {
    detail::check_noise_sigma<4>("quadrature_sigma", sigma, {"h0", "h90", "m0", "m90"});
    detail::check_tau("quadrature_sigma", t_mid_minus_t_ref);
    if (!std::isfinite(h0) || !std::isfinite(h90) || !std::isfinite(m0) || !std::isfinite(m90))
        return {};
    const double mm = m0 * m0 + m90 * m90;
    if (mm == 0.0) return {};
    const double inv_mm = 1.0 / mm;
    const double r = (h0 * m0 + h90 * m90) * inv_mm;
    if (!(r < 1.0)) return {};
    const double D = plan.beat_rad_s();
    const double dw_dr = -D / ((1.0 - r) * (1.0 - r));
    const double a0 = m0 * inv_mm, a90 = m90 * inv_mm;
    return detail::propagate_closed_form<4>(
        plan, dw_dr, {a0, a90, (h0 - 2.0 * r * m0) * inv_mm, (h90 - 2.0 * r * m90) * inv_mm},
        {0.0, 0.0, a90, -a0}, sigma, t_mid_minus_t_ref);
}

/// The model fit (pixel_fitter): sigma of phi(t_ref) and dw at the estimate,
/// `sigma[j]` the noise std of subframe j in the units `model` predicts.
///
/// pixel_fitter minimises the unweighted sum of squares, so its first-order
/// covariance is the sandwich C = (J^T J)^-1 J^T S J (J^T J)^-1, S = diag(sigma^2),
/// J the Jacobian of the exact forward model in (a, phi(t_ref), dw) (harmonics
/// included). With equal sigmas, or exactly three subframes (J square), this is
/// F^-1 with F = J^T S^-1 J, the Cramer-Rao bound (crlb.hpp) at the estimate. With
/// unequal sigmas and more subframes the unweighted fit is worse than that bound,
/// and C says by how much (a weighted fit would attain cramer_rao_bound).
///
/// Local only: an ambiguous pixel (fit_status::ambiguous) has another solution
/// the curvature cannot see, and near-rank-deficient Jacobians (two solutions
/// about to merge) make the linearisation fail before C diverges. Evaluated at the
/// estimate, not the truth, the sigma itself carries a relative error O(sigma / a).
/// Costs 5 forward-model evaluations per subframe (the model's numerical gradient); the
/// overload for the tables (fast_fit.hpp) costs one table evaluation for all subframes.
namespace detail {

/// fit_sigma from the Jacobian rows of the model at the estimate; `row(j)`
/// gives d(A - B of subframe j)/d(a, phi, dw).
template <class Row>
estimate_sigma fit_sigma_of_rows(std::size_t n, Row&& row, const pixel_parameters& estimate,
                                 std::span<const double> sigma, double illumination_hz) {
    if (sigma.size() != n)
        throw domain_error("fit_sigma: " + std::to_string(sigma.size()) + " noise levels for " +
                           std::to_string(n) + " subframes");
    for (std::size_t j = 0; j < sigma.size(); ++j)
        if (!valid_noise_sigma(sigma[j]))
            throw_bad_noise_sigma("fit_sigma", "subframe " + std::to_string(j), sigma[j]);
    if (!std::isfinite(estimate.amplitude) || !std::isfinite(estimate.phase_ref_rad) ||
        !std::isfinite(estimate.doppler_shift) || estimate.amplitude == 0.0)
        return {};
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero(), JtSJ = Eigen::Matrix3d::Zero();
    for (std::size_t j = 0; j < n; ++j) {
        const std::array<double, 3> g = row(j);
        const Eigen::Vector3d r(g[0], g[1], g[2]);
        JtJ.noalias() += r * r.transpose();
        JtSJ.noalias() += (sigma[j] * sigma[j]) * r * r.transpose();
    }
    // The columns carry different units (electrons per unit a, per rad, per rad/s):
    // equilibrate so that the rank test is about geometry, not units.
    const Eigen::Vector3d d = JtJ.diagonal();
    if (!(d.minCoeff() > 0.0) || !d.allFinite()) return {};
    const Eigen::Vector3d s = d.cwiseSqrt().cwiseInverse();
    const Eigen::Matrix3d A = s.asDiagonal() * JtJ * s.asDiagonal();
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
    if (!lu.isInvertible()) return {};
    const Eigen::Matrix3d Ainv = lu.inverse();
    const Eigen::Matrix3d C =
        s.asDiagonal() * (Ainv * (s.asDiagonal() * JtSJ * s.asDiagonal()) * Ainv) * s.asDiagonal();
    const double per_unit = 2.0 * two_pi * illumination_hz / speed_of_light;
    estimate_sigma out;
    if (C(2, 2) >= 0.0 && std::isfinite(C(2, 2))) out.velocity_mps = std::sqrt(C(2, 2)) / per_unit;
    if (C(1, 1) >= 0.0 && std::isfinite(C(1, 1))) out.depth_m = std::sqrt(C(1, 1)) / per_unit;
    return out;
}

} // namespace detail

template <periodic_signal Sensor, periodic_signal Illumination>
estimate_sigma fit_sigma(const pixel_model<Sensor, Illumination>& model,
                         const pixel_parameters& estimate, std::span<const double> sigma) {
    return detail::fit_sigma_of_rows(
        model.size(),
        [&](std::size_t j) { return model.gradient(j, estimate, model.predict(j, estimate)); },
        estimate, sigma, model.model().illumination_hz);
}

} // namespace dtof
