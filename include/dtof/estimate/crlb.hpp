#pragma once
// The Cramer-Rao lower bound of a pixel's velocity, depth and amplitude for a
// plan, a set of subframes and a Gaussian noise level per subframe (model.md,
// "The physical limit"): the yardstick every estimator is measured against.
// Fisher information F = J^T diag(1 / sigma_j^2) J with J the Jacobian of the
// exact forward model in (a, phi(t_ref), dw); the bound is diag(F^-1).
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <span>

#include "../core/error.hpp"
#include "pixel_model.hpp"

namespace dtof {

struct cramer_rao {
    double amplitude = std::numeric_limits<double>::infinity(); ///< std of a
    double phase_rad = std::numeric_limits<double>::infinity(); ///< std of phi(t_ref)
    double doppler_shift_rad_s = std::numeric_limits<double>::infinity();
    double velocity_mps = std::numeric_limits<double>::infinity();
    double depth_m = std::numeric_limits<double>::infinity(); ///< co-located source
    Eigen::Matrix3d fisher = Eigen::Matrix3d::Zero();
};

/// The bound at the true parameters `p` with noise std `sigma[j]` [electrons] on
/// subframe j's A - B. Infinite where the information matrix is singular
/// (e.g. zero amplitude).
template <periodic_signal Sensor, periodic_signal Illumination>
cramer_rao cramer_rao_bound(const pixel_model<Sensor, Illumination>& model,
                            const pixel_parameters& p, std::span<const double> sigma) {
    if (sigma.size() != model.size())
        throw domain_error("cramer_rao_bound: " + std::to_string(sigma.size()) +
                           " noise levels for " + std::to_string(model.size()) + " subframes");
    cramer_rao out;
    for (std::size_t j = 0; j < model.size(); ++j) {
        if (!(sigma[j] > 0) || !std::isfinite(sigma[j]))
            throw domain_error("cramer_rao_bound: the noise level of subframe " +
                               std::to_string(j) + " must be positive and finite");
        const auto g = model.gradient(j, p, model.predict(j, p));
        const Eigen::Vector3d row(g[0], g[1], g[2]);
        out.fisher.noalias() += row * row.transpose() / (sigma[j] * sigma[j]);
    }
    // The columns carry different units (per unit a, per rad, per rad/s): equilibrate, so
    // that the rank test is about geometry, not units (a in electrons per second spans
    // 18 orders of magnitude against dw otherwise).
    const Eigen::Vector3d d = out.fisher.diagonal();
    if (!(d.minCoeff() > 0.0) || !d.allFinite()) return out;
    const Eigen::Vector3d s = d.cwiseSqrt().cwiseInverse();
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(s.asDiagonal() * out.fisher * s.asDiagonal());
    if (!lu.isInvertible()) return out;
    const Eigen::Matrix3d cov = s.asDiagonal() * lu.inverse() * s.asDiagonal();
    if (!(cov(0, 0) >= 0 && cov(1, 1) >= 0 && cov(2, 2) >= 0)) return out;
    const double w_g = two_pi * model.model().illumination_hz;
    out.amplitude = std::sqrt(cov(0, 0));
    out.phase_rad = std::sqrt(cov(1, 1));
    out.doppler_shift_rad_s = std::sqrt(cov(2, 2));
    out.velocity_mps = out.doppler_shift_rad_s * speed_of_light / (2.0 * w_g);
    out.depth_m = out.phase_rad * speed_of_light / (2.0 * w_g);
    return out;
}

/// The same bound with one noise level for every subframe.
template <periodic_signal Sensor, periodic_signal Illumination>
cramer_rao cramer_rao_bound(const pixel_model<Sensor, Illumination>& model,
                            const pixel_parameters& p, double sigma) {
    const std::vector<double> s(model.size(), sigma);
    return cramer_rao_bound(model, p, std::span<const double>(s));
}

} // namespace dtof
