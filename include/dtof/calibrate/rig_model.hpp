#pragma once
// The rig_model calibration (docs/calibration.md, "The rig model"): from a
// sweep of a static target, the rig's correlation harmonics, the exposure it
// really integrates, and each pixel's fixed-pattern phase.
//
// Why a model and not correction curves. With harmonics in both signals every
// reading is a sum over harmonics k of A_k = g_k c_k (illumination times
// sensor) times the exact window integral of harmonic k, at k times the
// fundamental's phase and Doppler shift (the cross terms k != l integrate to
// about 1 / (2 pi f T) ~ 1e-5 and are kept in the model anyway). So the static
// leak, the wiggling of the phase and the harmonics' part of the Doppler
// response are all one function of the few complex numbers A_k and of the
// exposure; a fit of the exact forward model with them is exact for any
// depth and velocity, where curves fitted over phase and velocity must
// interpolate between the sweep's steps.
//
// What is fitted. Reading y of subframe j in sweep step n at pixel p:
//     y = a_p sum_k Re-part of A_k W_k(n, j; L_p),   L_p = 2 d_p + dL_p,
// with a_p the pixel's light, d_p the target's distance along its ray and
// dL_p its fixed-pattern path (delay) offset; A_1 = 1 fixes the scale and the
// phase origin (a_p and dL_p absorb them). The readings are linear in A_k and
// a_p; the exposure and dL_p enter through the windows. Alternating
// Gauss-Newton: the shared parameters (A_2 .. A_K, the exposure) from a
// spread subset of pixels, each pixel's (a_p, dL_p) given them, then a last
// pass over every pixel.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/QR>

#include "../core/constants.hpp"
#include "../model/forward.hpp"
#include "calibration.hpp"

namespace dtof {

struct rig_model_options {
    int harmonics = 5;        ///< correlation harmonics fitted, 1 .. 9
    int iterations = 6;       ///< alternations of shared and per-pixel fits
    int subset_pixels = 2048; ///< pixels the shared parameters are fitted on
    bool fit_exposure = true; ///< fit the exposure error (else the programmed T)
    /// Harmonics of the reference's leak of constant light; -1: as many as the
    /// sweep's P distinct phase steps separate, below P / 2 (and at most `harmonics`).
    int leak_harmonics = -1;
    /// Scale of the leak coefficients' prior (per unit light, against the
    /// fundamental's window): see fit_rig_model.
    double leak_prior = 10.0;
};

/// What fit_rig_model determined.
struct rig_model_fit {
    rig_model_parameters parameters;
    image_buffer<float> fixed_pattern_rad; ///< 2 pi f_g dL_p / c, NaN where uncalibrated
    image_buffer<float> light;             ///< a_p [electrons per unit window integral]
    calibration_residuals residuals;
    /// Standard errors of the shared parameters from the fit's covariance:
    /// (real, imaginary) of A_2 .. A_K, the static offsets per unit light,
    /// then the exposure [s].
    std::vector<double> standard_errors;
};

namespace detail {} // namespace detail

/// One of the two signals of a rig model (rig_forward_model): the sensor's
/// carries the correlation harmonics A_k, the light's unit ones. Only matched
/// harmonics of the two correlate, through their difference frequency: the
/// rig model describes A_k, not the two waveforms, so it cannot predict the
/// cross terms k != l or the sum-frequency terms (each ~1 / (2 pi f T) ~ 4e-6
/// of the signal); leaving them out of the reconstruction as out of the
/// calibration keeps the two consistent.
struct rig_harmonics : harmonic_series {};

/// The correlation integral of a rig model (see rig_harmonics): the
/// difference-frequency term of `correlate` for every matched harmonic k.
inline double correlate(const rig_harmonics& sensor, const rig_harmonics& light,
                        double illumination_hz, const exposure_window& w, const received_light& s) {
    const double T = w.exposure_s;
    const double t_mid = w.midpoint_s();
    const double f_j = w.sensor_frequency_hz;
    const double f_g = illumination_hz;
    const double rate = s.path_rate_mps / speed_of_light;
    const double rx_cycles =
        detail::frac(detail::fractional_cycles(f_g, t_mid) -
                     detail::fractional_cycles(f_g, s.path_length_at(t_mid) / speed_of_light));
    const double sensor_cycles = detail::fractional_cycles(f_j, t_mid);
    double total = 0.0;
    const std::size_t n = std::min(sensor.harmonic_count(), light.harmonic_count());
    for (std::size_t k = 1; k <= n; ++k) {
        const double c = sensor.amplitude(k) * light.amplitude(k);
        if (c == 0.0) continue;
        const double kd = static_cast<double>(k);
        const double a =
            two_pi * detail::frac(kd * sensor_cycles) + kd * w.phase_rad + sensor.phase(k);
        const double b = two_pi * detail::frac(kd * rx_cycles) + light.phase(k);
        const double shift_half = kd * pi * f_g * rate * T;
        const double diff_cycles = detail::scaled_difference(kd, f_j, kd, f_g) * T;
        total += 0.5 * s.amplitude * c * detail::window_gain(diff_cycles, shift_half, T) *
                 std::cos(a - b);
    }
    return total;
}

namespace detail {

/// The forward model of a rig from its correlation harmonics A_k.
inline measurement_model<rig_harmonics, rig_harmonics>
rig_forward_model(double illumination_hz, double exposure_s,
                  const std::vector<harmonic>& correlation) {
    rig_harmonics sensor, light;
    sensor.coefficients = correlation;
    light.coefficients.assign(correlation.size(), harmonic{1.0, 0.0});
    return {illumination_hz, exposure_s, sensor, light, 1.0};
}

/// One reading of the sweep at one pixel: which frame and subframe.
struct rig_reading {
    std::size_t frame;
    std::size_t subframe;
};

class rig_model_problem {
  public:
    rig_model_problem(std::span<const sweep_frame> sweep, int harmonics, int leak_harmonics)
        : sweep_(sweep), K_(harmonics), Kl_(leak_harmonics) {
        const capture_meta& m = sweep.front().meta;
        f_g_ = m.illumination_hz;
        for (std::size_t n = 0; n < sweep.size(); ++n)
            for (std::size_t j = 0; j < sweep[n].meta.subframes.size(); ++j)
                if (!sweep[n].values[j].empty()) readings_.push_back({n, j});
    }

    std::size_t reading_count() const { return readings_.size(); }
    /// Columns of the basis: 2 K correlation harmonics, then 2 K harmonics of
    /// the reference's leak of constant light.
    std::size_t columns() const { return static_cast<std::size_t>(2 * K_ + 2 * Kl_); }
    int leak_harmonics() const { return Kl_; }
    int harmonics() const { return K_; }
    double illumination_hz() const { return f_g_; }

    /// The unit-light basis B_q of every reading at path length L and exposure T,
    /// q = 2 (k - 1) + {0: real, 1: imaginary}: harmonic k of the sensor at phase
    /// 0 or pi / 2 against harmonic k of the light: the difference-frequency
    /// term of `correlate` for a static target. Left out: the sum-frequency
    /// terms and the cross terms k != l, each ~1 / (2 pi f T) ~ 4e-6 of the
    /// signal, which oscillate at the modulation frequency with the exposure's
    /// length, so that no exposure known to less than a nanosecond predicts them.
    void basis(double L, double T, std::vector<double>& out) const {
        const std::size_t nq = columns();
        out.assign(readings_.size() * nq, 0.0);
        const double path_cycles = detail::fractional_cycles(f_g_, L / speed_of_light);
        for (std::size_t r = 0; r < readings_.size(); ++r) {
            const auto& rd = readings_[r];
            const subframe& s = sweep_[rd.frame].meta.subframes[rd.subframe];
            const double t_mid = s.start_s + 0.5 * T;
            const double f_j = s.sensor_frequency_hz;
            const double rx = detail::frac(detail::fractional_cycles(f_g_, t_mid) - path_cycles);
            const double sensor_cycles = detail::fractional_cycles(f_j, t_mid);
            for (int k = 1; k <= K_; ++k) {
                const double kd = static_cast<double>(k);
                const double a = two_pi * detail::frac(kd * sensor_cycles) + kd * s.phase_rad;
                const double b = two_pi * detail::frac(kd * rx);
                const double gd =
                    0.5 *
                    detail::window_gain(detail::scaled_difference(kd, f_j, kd, f_g_) * T, 0.0, T);
                const std::size_t q = static_cast<std::size_t>(2 * (k - 1));
                // phase pi / 2 on the sensor: cos(x + pi / 2) = -sin(x)
                out[r * nq + q] = gd * std::cos(a - b);
                out[r * nq + q + 1] = -gd * std::sin(a - b);
                if (k > Kl_) continue;
                const double gl = detail::window_gain(kd * f_j * T, 0.0, T);
                out[r * nq + static_cast<std::size_t>(2 * K_) + q] = gl * std::cos(a);
                out[r * nq + static_cast<std::size_t>(2 * K_) + q + 1] = -gl * std::sin(a);
            }
        }
    }

    /// Prediction per unit light from a basis and coefficients x (2 K entries).
    void predict(const std::vector<double>& B, const std::vector<double>& x,
                 std::vector<double>& out) const {
        const std::size_t nq = columns();
        out.assign(readings_.size(), 0.0);
        for (std::size_t r = 0; r < readings_.size(); ++r) {
            double s = 0.0;
            for (std::size_t q = 0; q < nq; ++q)
                s += x[q] * B[r * nq + q];
            out[r] = s;
        }
    }

    /// The reading r at pixel i, whether it is usable, and its weight (1 / var, or 1).
    bool reading(std::size_t r, std::size_t i, double& y, double& w) const {
        const auto& rd = readings_[r];
        const sweep_frame& f = sweep_[rd.frame];
        if (!f.valid[rd.subframe].empty() && !f.valid[rd.subframe][i]) return false;
        y = f.values[rd.subframe][i];
        if (!std::isfinite(y)) return false;
        w = 1.0;
        if (!f.variance.empty() && !f.variance[rd.subframe].empty()) {
            const double v = f.variance[rd.subframe][i];
            if (!(v > 0) || !std::isfinite(v)) return false;
            w = 1.0 / v;
        }
        return true;
    }

  private:
    std::span<const sweep_frame> sweep_;
    int K_, Kl_;
    double f_g_ = 0.0;
    std::vector<rig_reading> readings_;
};

/// One pixel's state: light a, path offset dL, and whether it is calibrated.
struct rig_pixel {
    double a = 0.0;
    double dL = 0.0;
    bool ok = false;
};

/// Fits (a, dL) of one pixel given the shared coefficients, starting from dL
/// (or from a grid over one period of the path when `search`).
inline rig_pixel fit_rig_pixel(const rig_model_problem& pb, std::size_t i, double L0, double T,
                               const std::vector<double>& x, rig_pixel start, bool search) {
    const double period = speed_of_light / pb.illumination_hz();
    std::vector<double> y(pb.reading_count()), w(pb.reading_count());
    std::vector<char> use(pb.reading_count());
    std::size_t used = 0;
    for (std::size_t r = 0; r < pb.reading_count(); ++r) {
        use[r] = pb.reading(r, i, y[r], w[r]) ? 1 : 0;
        used += use[r] ? 1 : 0;
    }
    if (used < 3) return {};
    std::vector<double> B, P, Pd;
    // the light a for a prediction P, and the weighted residual sum of squares
    auto light = [&](const std::vector<double>& p, double& a) {
        double num = 0.0, den = 0.0;
        for (std::size_t r = 0; r < p.size(); ++r)
            if (use[r]) {
                num += w[r] * y[r] * p[r];
                den += w[r] * p[r] * p[r];
            }
        a = den > 0 ? num / den : 0.0;
        double rss = 0.0;
        for (std::size_t r = 0; r < p.size(); ++r)
            if (use[r]) rss += w[r] * (y[r] - a * p[r]) * (y[r] - a * p[r]);
        return rss;
    };
    rig_pixel px = start;
    if (search) {
        double best = std::numeric_limits<double>::infinity();
        constexpr int steps = 24;
        for (int g = 0; g < steps; ++g) {
            const double dL = period * (static_cast<double>(g) / steps - 0.5);
            pb.basis(L0 + dL, T, B);
            pb.predict(B, x, P);
            double a = 0.0;
            const double rss = light(P, a);
            if (a > 0 && rss < best) {
                best = rss;
                px.dL = dL;
                px.a = a;
            }
        }
    }
    const double h = 1e-5 * period;
    for (int it = 0; it < 6; ++it) {
        pb.basis(L0 + px.dL, T, B);
        pb.predict(B, x, P);
        pb.basis(L0 + px.dL + h, T, B);
        pb.predict(B, x, Pd);
        double a = 0.0;
        light(P, a);
        double num = 0.0, den = 0.0;
        for (std::size_t r = 0; r < P.size(); ++r)
            if (use[r]) {
                const double J = a * (Pd[r] - P[r]) / h;
                num += w[r] * J * (y[r] - a * P[r]);
                den += w[r] * J * J;
            }
        if (!(den > 0)) break;
        const double step = std::clamp(num / den, -0.05 * period, 0.05 * period);
        px.dL += step;
        px.a = a;
        if (std::fabs(step) < 1e-9 * period) break;
    }
    pb.basis(L0 + px.dL, T, B);
    pb.predict(B, x, P);
    light(P, px.a);
    px.ok = px.a > 0 && std::isfinite(px.dL);
    // keep the offset within half a period of the target's own path
    px.dL -= period * std::nearbyint(px.dL / period);
    return px;
}

} // namespace detail

/// Fits the rig model to a sweep of a static target at distance
/// `target_depth_m` along every pixel's ray [m]. Every frame's values must be
/// W x H; subframes with empty values are not used.
inline rig_model_fit fit_rig_model(std::span<const sweep_frame> sweep,
                                   image_view<const float> target_depth_m,
                                   const rig_model_options& options = {}) {
    if (sweep.empty()) throw calibration_error("fit_rig_model: the sweep has no captures");
    if (options.harmonics < 1 || options.harmonics > 9)
        throw calibration_error("fit_rig_model: harmonics must be 1 to 9, got " +
                                std::to_string(options.harmonics));
    const capture_meta& m0 = sweep.front().meta;
    const int W = m0.width, H = m0.height;
    require_size(target_depth_m, W, H, "fit_rig_model: the target depth map");
    const std::size_t npix = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
    // The leak does not depend on the target's distance, only on the sensor's phase, so
    // harmonics k and P - k of it look alike over P phase steps: fit those below P / 2.
    int leak = options.leak_harmonics;
    if (leak < 0) {
        std::vector<double> phases;
        for (const auto& f : sweep) {
            const double p = f.step.phase_offset_rad;
            if (std::none_of(phases.begin(), phases.end(), [&](double q) {
                    return std::fabs(std::remainder(p - q, two_pi)) < 1e-6;
                }))
                phases.push_back(p);
        }
        leak = std::min(options.harmonics, (static_cast<int>(phases.size()) - 1) / 2);
    }
    const detail::rig_model_problem pb(sweep, options.harmonics, std::max(leak, 0));
    const int K = options.harmonics;
    const std::size_t nq = pb.columns();
    std::vector<double> x(nq, 0.0);
    x[0] = 1.0;
    double T = m0.exposure_s;

    auto L_of = [&](std::size_t i) {
        return 2.0 * static_cast<double>(
                         target_depth_m(static_cast<int>(i % W), static_cast<int>(i / W)));
    };
    // a spread subset of pixels with a finite target distance
    std::vector<std::size_t> subset;
    {
        const std::size_t stride = std::max<std::size_t>(
            1, npix / static_cast<std::size_t>(std::max(options.subset_pixels, 1)));
        for (std::size_t i = stride / 2; i < npix; i += stride)
            if (std::isfinite(L_of(i)) && L_of(i) > 0) subset.push_back(i);
    }
    if (subset.empty())
        throw calibration_error("fit_rig_model: the target depth map has no positive, finite "
                                "distance");
    std::vector<detail::rig_pixel> px(npix);
    for (std::size_t i : subset)
        px[i] = detail::fit_rig_pixel(pb, i, L_of(i), T, x, {}, true);

    // the shared unknowns: A_2 .. A_K (real, imaginary) and the exposure
    const std::size_t nu = nq - 2 + (options.fit_exposure ? 1 : 0);
    Eigen::MatrixXd N(static_cast<Eigen::Index>(nu), static_cast<Eigen::Index>(nu));
    Eigen::VectorXd g(static_cast<Eigen::Index>(nu));
    std::vector<double> B, Bt, P, Pt, row(nu);
    std::vector<double> se;
    for (int outer = 0; outer < options.iterations; ++outer) {
        N.setZero();
        g.setZero();
        double rss = 0.0, count = 0.0;
        const double hT = 1e-9 * T;
        // Variable projection: each pixel's own unknowns (a, dL) are eliminated
        // from its normal equations (Schur complement), so the shared step
        // already accounts for how a and dL would follow it.
        const double hL = 1e-6 * speed_of_light / pb.illumination_hz();
        std::vector<double> Bl, Pl;
        Eigen::MatrixXd C(static_cast<Eigen::Index>(nu), 2);
        for (std::size_t i : subset) {
            if (!px[i].ok) continue;
            const double L = L_of(i) + px[i].dL;
            pb.basis(L, T, B);
            pb.predict(B, x, P);
            pb.basis(L + hL, T, Bl);
            pb.predict(Bl, x, Pl);
            if (options.fit_exposure) {
                pb.basis(L, T + hT, Bt);
                pb.predict(Bt, x, Pt);
            }
            C.setZero();
            Eigen::Matrix2d M = Eigen::Matrix2d::Zero();
            Eigen::Vector2d ge = Eigen::Vector2d::Zero();
            for (std::size_t r = 0; r < pb.reading_count(); ++r) {
                double y = 0, w = 0;
                if (!pb.reading(r, i, y, w)) continue;
                const double res = y - px[i].a * P[r];
                for (std::size_t q = 2; q < nq; ++q)
                    row[q - 2] = px[i].a * B[r * nq + q];
                if (options.fit_exposure) row[nu - 1] = px[i].a * (Pt[r] - P[r]) / hT * T;
                const Eigen::Vector2d jp(P[r], px[i].a * (Pl[r] - P[r]) / hL);
                M += w * jp * jp.transpose();
                ge += w * jp * res;
                for (std::size_t u = 0; u < nu; ++u) {
                    g(static_cast<Eigen::Index>(u)) += w * row[u] * res;
                    C.row(static_cast<Eigen::Index>(u)) += w * row[u] * jp.transpose();
                    for (std::size_t v = 0; v < nu; ++v)
                        N(static_cast<Eigen::Index>(u), static_cast<Eigen::Index>(v)) +=
                            w * row[u] * row[v];
                }
                rss += w * res * res;
                count += 1.0;
            }
            const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
            if (std::fabs(det) > 0) {
                Eigen::Matrix2d Mi;
                Mi << M(1, 1) / det, -M(0, 1) / det, -M(1, 0) / det, M(0, 0) / det;
                N -= C * Mi * C.transpose();
                g -= C * (Mi * ge);
            }
        }
        if (nu > 0) {
            // A weak prior on the leak, |x| ~ leak_prior: physically it is about
            // (the light's constant part / its fundamental) times the sensor's
            // harmonic, of order 1; without the prior, noise trades it against the
            // exposure's error along their near-degenerate direction. In chi^2
            // units when the readings have variances.
            const double prior = 1.0 / (options.leak_prior * options.leak_prior);
            for (std::size_t q = static_cast<std::size_t>(2 * K); q < nq; ++q) {
                const auto u = static_cast<Eigen::Index>(q - 2);
                N(u, u) += prior;
                g(u) -= prior * x[q];
            }
            // equilibrate, then a rank-revealing solve
            Eigen::VectorXd d = N.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
            const Eigen::MatrixXd Ns = d.asDiagonal() * N * d.asDiagonal();
            Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Ns);
            qr.setThreshold(1e-10);
            if (qr.rank() < static_cast<Eigen::Index>(nu))
                throw calibration_error(
                    "the sweep cannot separate the rig's " + std::to_string(K) +
                    " correlation harmonics" + (options.fit_exposure ? " and its exposure" : "") +
                    " (rank " + std::to_string(qr.rank()) + " of " + std::to_string(nu) +
                    "): use more distinct phase steps (at least 2 K + 1 = " +
                    std::to_string(2 * K + 1) +
                    " phases over a turn, or a target whose distance varies more over the "
                    "view) or fewer harmonics");
            const Eigen::VectorXd step = d.asDiagonal() * qr.solve(d.asDiagonal() * g);
            for (std::size_t q = 2; q < nq; ++q)
                x[q] += step(static_cast<Eigen::Index>(q - 2));
            if (options.fit_exposure) T *= 1.0 + step(static_cast<Eigen::Index>(nu - 1));
            // standard errors: diag of N^-1 scaled by the residual variance per weight
            const double dof = std::max(count - static_cast<double>(nu + 2 * subset.size()), 1.0);
            const Eigen::MatrixXd cov = d.asDiagonal() * qr.inverse() * d.asDiagonal();
            se.assign(nu, 0.0);
            for (std::size_t u = 0; u < nu; ++u)
                se[u] = std::sqrt(
                    std::max(cov(static_cast<Eigen::Index>(u), static_cast<Eigen::Index>(u)), 0.0) *
                    rss / dof);
            if (options.fit_exposure) se[nu - 1] *= T;
        }
        for (std::size_t i : subset)
            if (px[i].ok) px[i] = detail::fit_rig_pixel(pb, i, L_of(i), T, x, px[i], false);
    }

    // every pixel with the final shared parameters, starting from the subset's
    // median offset (the fixed pattern is small) and searching where that fails
    std::vector<double> offsets;
    for (std::size_t i : subset)
        if (px[i].ok) offsets.push_back(px[i].dL);
    if (offsets.empty())
        throw calibration_error("fit_rig_model: no pixel of the sweep could be fitted (no light, "
                                "or no usable readings)");
    std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
    const detail::rig_pixel typical{0.0, offsets[offsets.size() / 2], false};
    for (std::size_t i = 0; i < npix; ++i) {
        const double L = L_of(i);
        if (!std::isfinite(L) || !(L > 0)) {
            px[i] = {};
            continue;
        }
        const bool in_subset = std::binary_search(subset.begin(), subset.end(), i);
        px[i] =
            detail::fit_rig_pixel(pb, i, L, T, x, in_subset && px[i].ok ? px[i] : typical, false);
        if (!px[i].ok) px[i] = detail::fit_rig_pixel(pb, i, L, T, x, {}, true);
    }

    rig_model_fit out;
    out.standard_errors = se;
    out.parameters.exposure_s = T;
    out.parameters.correlation_harmonics.clear();
    for (int k = 0; k < K; ++k) {
        const double re = x[static_cast<std::size_t>(2 * k)],
                     im = x[static_cast<std::size_t>(2 * k + 1)];
        out.parameters.correlation_harmonics.push_back({std::hypot(re, im), std::atan2(im, re)});
    }
    // per unit light, the homodyne magnitude is T / 2 (the fundamental's window)
    for (int k = 0; k < pb.leak_harmonics(); ++k) {
        const double re = x[static_cast<std::size_t>(2 * K + 2 * k)] / (0.5 * T);
        const double im = x[static_cast<std::size_t>(2 * K + 2 * k + 1)] / (0.5 * T);
        out.parameters.reference_leak.push_back({std::hypot(re, im), std::atan2(im, re)});
    }
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    out.fixed_pattern_rad = image_buffer<float>(W, H, nan);
    out.light = image_buffer<float>(W, H, nan);
    out.residuals.rms_map = image_buffer<float>(W, H, nan);
    double sum2 = 0.0, sumw2 = 0.0;
    std::size_t n_read = 0, n_pix = 0;
    bool weighted = true;
    std::vector<double> P2;
    for (std::size_t i = 0; i < npix; ++i) {
        if (!px[i].ok) continue;
        pb.basis(L_of(i) + px[i].dL, T, B);
        pb.predict(B, x, P2);
        double s2 = 0.0;
        std::size_t n = 0;
        for (std::size_t r = 0; r < pb.reading_count(); ++r) {
            double y = 0, w = 0;
            if (!pb.reading(r, i, y, w)) continue;
            const double e = y - px[i].a * P2[r];
            s2 += e * e;
            sumw2 += w * e * e;
            ++n;
            weighted = weighted && w != 1.0;
        }
        if (n == 0) continue;
        sum2 += s2;
        n_read += n;
        ++n_pix;
        out.residuals.rms_map[i] = static_cast<float>(std::sqrt(s2 / static_cast<double>(n)));
        out.fixed_pattern_rad[i] =
            static_cast<float>(two_pi * pb.illumination_hz() * px[i].dL / speed_of_light);
        out.light[i] = static_cast<float>(px[i].a);
    }
    out.residuals.readings = n_read;
    out.residuals.pixels = n_pix;
    out.residuals.rms_e = n_read ? std::sqrt(sum2 / static_cast<double>(n_read)) : 0.0;
    out.residuals.normalised_rms = n_read && weighted
                                       ? std::sqrt(sumw2 / static_cast<double>(n_read))
                                       : std::numeric_limits<double>::quiet_NaN();
    return out;
}

} // namespace dtof
