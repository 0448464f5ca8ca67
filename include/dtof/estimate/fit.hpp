#pragma once
// Per-pixel model fit (model.md, "Motion between subframes"): the unknowns
// (a, phi(t_ref), dw) of the exact forward model fitted to any set of
// subframes, timings and known harmonic coefficients.
//
// How: for sinusoidal fundamentals the measurements are linear in
// (a cos phi, a sin phi) once dw is fixed, so the residual profiled over a
// fine grid of dw (precomputed once per capture, shared by every pixel) finds
// every candidate solution in the admissible speed range. Each candidate is
// refined by Levenberg-Marquardt on the full model, harmonics included. More
// than one distinct solution that explains the data (exactly, or within the
// noise) marks the pixel ambiguous: the fit never picks one silently.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "../core/error.hpp"
#include "phase.hpp"
#include "pixel_model.hpp"

namespace dtof {

struct fit_options {
    double max_speed_mps = 150.0; ///< admissible |v|: solutions are searched in [-v, v]
    double noise_sigma = 0.0;     ///< std of each A - B [electrons]; 0: noise-free data
    int max_iterations = 50;      ///< Levenberg-Marquardt iterations per candidate
    int max_candidates = 4;       ///< profile minima refined per pixel
    /// How far, relative RMS, the model itself may be from the data: a solution
    /// explains the data when its residual is within this plus the noise. 1e-6
    /// for the exact model; a calibrated rig model omits terms of ~1e-5.
    double model_tolerance = 1e-6;
    /// tabulated_fitter (fast_fit.hpp) only: false sends every pixel through
    /// the reference fit (pixel_fitter), to check the tables or time them.
    bool tabulated = true;
};

enum class fit_status {
    ok,            ///< one solution explains the data
    ambiguous,     ///< several distinct (velocity, depth) explain the data
    not_converged, ///< the refinement did not settle, or no solution fits within the noise
    no_signal,     ///< all measurements zero, or not finite
};

struct fit_result {
    double amplitude = std::numeric_limits<double>::quiet_NaN();
    double phase_ref_rad = std::numeric_limits<double>::quiet_NaN();
    double doppler_shift_rad_s = std::numeric_limits<double>::quiet_NaN();
    double velocity_mps = std::numeric_limits<double>::quiet_NaN();
    double depth_m = std::numeric_limits<double>::quiet_NaN(); ///< at t_ref, co-located source
    fit_status status = fit_status::no_signal;
    int solutions = 0;  ///< distinct solutions that explain the data
    int iterations = 0; ///< of the returned solution's refinement (Levenberg-Marquardt, or
                        ///< Newton on the profile in tabulated_fitter)
    double residual_rms = std::numeric_limits<double>::quiet_NaN(); ///< [electrons]
    /// Another solution that explains the data as well (status == ambiguous).
    double alternative_velocity_mps = std::numeric_limits<double>::quiet_NaN();
    double alternative_depth_m = std::numeric_limits<double>::quiet_NaN();
};

namespace detail {

/// One refined solution of a fit.
struct fit_candidate {
    pixel_parameters p;
    double cost;
    int iterations;
    bool converged;
};

inline void fill_fit(fit_result& out, const pixel_parameters& p, double illumination_hz) {
    const double w_g = two_pi * illumination_hz;
    out.amplitude = p.amplitude;
    out.phase_ref_rad = wrap_phase(p.phase_ref_rad);
    out.doppler_shift_rad_s = p.doppler_shift;
    out.velocity_mps = p.doppler_shift * speed_of_light / (2.0 * w_g);
    out.depth_m = speed_of_light * out.phase_ref_rad / (2.0 * w_g);
}

/// The residual a solution may have and still explain the data: the model's
/// own tolerance of the signal plus a generous chi-square bound of the noise.
inline double accepted_cost(std::size_t n, double energy, const fit_options& o) {
    const double sigma2 = o.noise_sigma * o.noise_sigma;
    const double dof = static_cast<double>(n) - 3.0;
    const double chi2 = dof + 5.0 * std::sqrt(2.0 * std::max(dof, 1.0)) + 5.0;
    return o.model_tolerance * o.model_tolerance * energy + chi2 * sigma2;
}

/// Which refined solutions explain the data, and are they distinct? The same
/// decision for every fitter; `nearly_singular(p)` tests the Jacobian at p.
template <class NearlySingular>
fit_result decide_fit(std::span<fit_candidate> found, std::size_t n, double energy,
                      const fit_options& options, double illumination_hz,
                      NearlySingular&& nearly_singular) {
    fit_result out;
    if (found.empty()) return out;
    const double accept = accepted_cost(n, energy, options);
    std::sort(found.begin(), found.end(),
              [](const fit_candidate& x, const fit_candidate& y) { return x.cost < y.cost; });
    constexpr std::size_t max_distinct = 64;
    std::array<const fit_candidate*, max_distinct> distinct{};
    std::size_t distinct_count = 0;
    const double w_g = two_pi * illumination_hz;
    const double dw_limit = 2.0 * w_g * options.max_speed_mps / speed_of_light * (1.0 + 1e-9);
    const fit_candidate* best = nullptr; // the best inside the admissible speed range
    for (const auto& s : found) {
        if (std::fabs(s.p.doppler_shift) > dw_limit) continue;
        if (!best) best = &s;
        if (s.cost > accept) continue;
        bool seen = false;
        for (std::size_t k = 0; k < distinct_count; ++k) {
            const fit_candidate* d = distinct[k];
            // two refinements that reached the same minimum agree to working precision
            if (std::fabs(d->p.doppler_shift - s.p.doppler_shift) <=
                    1e-6 * (1.0 + std::fabs(s.p.doppler_shift)) &&
                std::fabs(std::remainder(d->p.phase_ref_rad - s.p.phase_ref_rad, two_pi)) < 1e-6)
                seen = true;
        }
        if (!seen && distinct_count < max_distinct) distinct[distinct_count++] = &s;
    }
    if (!best) {
        out.status = fit_status::not_converged;
        return out;
    }
    fill_fit(out, best->p, illumination_hz);
    out.iterations = best->iterations;
    out.residual_rms = std::sqrt(best->cost / static_cast<double>(n));
    out.solutions = static_cast<int>(distinct_count);
    if (distinct_count > 1) {
        out.status = fit_status::ambiguous;
        fit_result alt;
        fill_fit(alt, distinct[1]->p, illumination_hz);
        out.alternative_velocity_mps = alt.velocity_mps;
        out.alternative_depth_m = alt.depth_m;
    } else if (distinct_count == 0 || !best->converged) {
        out.status = fit_status::not_converged;
    } else if (nearly_singular(best->p)) {
        // Two solutions about to merge (or just missed by the grid): the data
        // do not pin the answer down, which is ambiguity too.
        out.status = fit_status::ambiguous;
    } else {
        out.status = fit_status::ok;
    }
    return out;
}

/// The Jacobian, with columns scaled to comparable units (a da, dphi, and
/// the dw that turns the phase by one radian over the capture), is close to
/// rank-deficient: singular values more than 1000 apart.
inline bool nearly_singular(const Eigen::Matrix3d& scaled_normal_matrix) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(scaled_normal_matrix, Eigen::EigenvaluesOnly);
    const auto& ev = eig.eigenvalues(); // ascending
    return !(ev[0] > 1e-6 * ev[2]);
}

} // namespace detail

template <periodic_signal Sensor, periodic_signal Illumination>
class pixel_fitter {
  public:
    pixel_fitter(const measurement_model<Sensor, Illumination>& model,
                 std::vector<exposure_window> subframes, double reference_time_s,
                 fit_options options = {})
        : full_(model, subframes, reference_time_s),
          fundamental_(fundamentals_of(model), subframes, reference_time_s), options_(options) {
        const std::size_t n = subframes.size();
        if (n < 3)
            throw domain_error(
                "pixel_fitter: " + std::to_string(n) +
                " subframes cannot determine amplitude, phase and Doppler shift; need 3 or more");
        if (!(options.max_speed_mps > 0) || !std::isfinite(options.max_speed_mps))
            throw domain_error("pixel_fitter: max_speed_mps must be positive and finite");
        // Grid step: the phase drift dw * (spread of subframe times) and the
        // heterodyne response (scale D ~ 2 pi / T) both change little per step.
        double lo = subframes.front().midpoint_s(), hi = lo, T = model.exposure_s;
        for (const auto& w : subframes) {
            lo = std::min(lo, w.midpoint_s());
            hi = std::max(hi, w.midpoint_s());
        }
        const double spread =
            std::max({hi - lo, std::fabs(hi - reference_time_s), std::fabs(lo - reference_time_s)});
        const double dw_max =
            2.0 * two_pi * model.illumination_hz * options.max_speed_mps / speed_of_light;
        double step = std::min(0.004 / std::max(spread, 1e-12), 0.02 * two_pi / T);
        std::size_t count = static_cast<std::size_t>(std::ceil(2.0 * dw_max / step)) + 1;
        count = std::clamp<std::size_t>(count, 65, 200'000);
        step_ = 2.0 * dw_max / static_cast<double>(count - 1);
        drift_scale_ = 1.0 / std::max(spread, 0.5 * T);
        grid_.resize(count);
        basis_.resize(count * n * 2);
        pinv_.resize(count * n * 2);
        for (std::size_t g = 0; g < count; ++g) {
            const double dw = -dw_max + step_ * static_cast<double>(g);
            grid_[g] = dw;
            double* P = &basis_[g * n * 2];
            double spp = 0, spq = 0, sqq = 0;
            for (std::size_t j = 0; j < n; ++j) {
                P[2 * j] = fundamental_.predict(j, {1.0, 0.0, dw});
                P[2 * j + 1] = fundamental_.predict(j, {1.0, pi / 2, dw});
                spp += P[2 * j] * P[2 * j];
                spq += P[2 * j] * P[2 * j + 1];
                sqq += P[2 * j + 1] * P[2 * j + 1];
            }
            const double det = spp * sqq - spq * spq;
            double* W = &pinv_[g * n * 2];
            for (std::size_t j = 0; j < n; ++j) {
                const double p = P[2 * j], q = P[2 * j + 1];
                W[2 * j] = det > 0 ? (sqq * p - spq * q) / det : 0.0;
                W[2 * j + 1] = det > 0 ? (spp * q - spq * p) / det : 0.0;
            }
        }
    }

    std::size_t subframe_count() const { return full_.size(); }
    const pixel_model<Sensor, Illumination>& model() const { return full_; }
    double grid_step_rad_s() const { return step_; }
    /// Points of the dw grid the residual is profiled on.
    std::size_t grid_size() const { return grid_.size(); }

    fit_result fit(std::span<const double> measurements) const {
        const std::size_t n = full_.size();
        if (measurements.size() != n)
            throw domain_error("pixel_fitter::fit: " + std::to_string(measurements.size()) +
                               " measurements for " + std::to_string(n) + " subframes");
        fit_result out;
        double energy = 0.0;
        for (double v : measurements) {
            if (!std::isfinite(v)) return out;
            energy += v * v;
        }
        if (energy == 0.0) return out;

        // 1. profile the residual over the dw grid
        const std::size_t G = grid_.size();
        std::vector<double> R(G);
        for (std::size_t g = 0; g < G; ++g) {
            const double* P = &basis_[g * n * 2];
            const double* W = &pinv_[g * n * 2];
            double zc = 0, zs = 0;
            for (std::size_t j = 0; j < n; ++j) {
                zc += W[2 * j] * measurements[j];
                zs += W[2 * j + 1] * measurements[j];
            }
            double r = 0;
            for (std::size_t j = 0; j < n; ++j) {
                const double e = measurements[j] - P[2 * j] * zc - P[2 * j + 1] * zs;
                r += e * e;
            }
            R[g] = r;
        }
        std::vector<std::size_t> minima;
        for (std::size_t g = 0; g < G; ++g) {
            const bool left = g == 0 || R[g] < R[g - 1];
            const bool right = g + 1 == G || R[g] <= R[g + 1];
            if (left && right) minima.push_back(g);
        }
        std::sort(minima.begin(), minima.end(),
                  [&](std::size_t x, std::size_t y) { return R[x] < R[y]; });
        if (minima.size() > static_cast<std::size_t>(options_.max_candidates))
            minima.resize(static_cast<std::size_t>(options_.max_candidates));

        // 2. refine each candidate on the full model
        std::vector<candidate> found;
        for (std::size_t g : minima) {
            double dw = grid_[g];
            if (g > 0 && g + 1 < G) { // parabolic vertex through the three grid points
                const double d = R[g - 1] - 2 * R[g] + R[g + 1];
                if (d > 0) dw += 0.5 * step_ * (R[g - 1] - R[g + 1]) / d;
            }
            const double* W = &pinv_[g * n * 2];
            double zc = 0, zs = 0;
            for (std::size_t j = 0; j < n; ++j) {
                zc += W[2 * j] * measurements[j];
                zs += W[2 * j + 1] * measurements[j];
            }
            pixel_parameters p{std::hypot(zc, zs), std::atan2(zs, zc), dw};
            if (!(p.amplitude > 0)) continue;
            found.push_back(refine(measurements, p));
        }
        if (found.empty()) return out;

        // 3. which solutions explain the data, and are they distinct?
        return detail::decide_fit(found, n, energy, options_, full_.model().illumination_hz,
                                  [&](const pixel_parameters& p) { return nearly_singular(p); });
    }

  private:
    using fundamental_model = measurement_model<harmonic_signal<1>, harmonic_signal<1>>;

    static fundamental_model fundamentals_of(const measurement_model<Sensor, Illumination>& m) {
        harmonic_signal<1> s{{{{m.sensor.amplitude(1), m.sensor.phase(1)}}}, 0.0};
        harmonic_signal<1> g{{{{m.illumination.amplitude(1), m.illumination.phase(1)}}}, 0.0};
        return {m.illumination_hz, m.exposure_s, s, g, m.electrons_per_unit};
    }

    bool nearly_singular(const pixel_parameters& p) const {
        Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
        for (std::size_t j = 0; j < full_.size(); ++j) {
            const auto g = full_.gradient(j, p, full_.predict(j, p));
            const Eigen::Vector3d row(g[0] * p.amplitude, g[1], g[2] * drift_scale_);
            JtJ.noalias() += row * row.transpose();
        }
        // the eigenvalues by the iterative solver, as this fit has always used
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(JtJ, Eigen::EigenvaluesOnly);
        const auto& ev = eig.eigenvalues(); // ascending
        return !(ev[0] > 1e-6 * ev[2]);
    }

    using candidate = detail::fit_candidate;

    /// Levenberg-Marquardt on the full model from a profile seed.
    candidate refine(std::span<const double> y, pixel_parameters p) const {
        const std::size_t n = full_.size();
        std::vector<double> pred(n), e(n), trial_pred(n), trial_e(n);
        auto evaluate = [&](const pixel_parameters& q, std::vector<double>& pr,
                            std::vector<double>& er) {
            double c = 0;
            for (std::size_t j = 0; j < n; ++j) {
                pr[j] = full_.predict(j, q);
                er[j] = y[j] - pr[j];
                c += er[j] * er[j];
            }
            return c;
        };
        double cost = evaluate(p, pred, e);
        double lambda = 1e-3;
        int it = 0;
        bool converged = false;
        for (; it < options_.max_iterations && !converged; ++it) {
            Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
            Eigen::Vector3d Jte = Eigen::Vector3d::Zero();
            for (std::size_t j = 0; j < n; ++j) {
                const auto gr = full_.gradient(j, p, pred[j]);
                const Eigen::Vector3d g(gr[0], gr[1], gr[2]);
                JtJ.noalias() += g * g.transpose();
                Jte += g * e[j];
            }
            bool improved = false;
            for (int tries = 0; tries < 16 && !improved; ++tries) {
                Eigen::Matrix3d A = JtJ;
                A.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-300);
                const Eigen::Vector3d d = A.ldlt().solve(Jte);
                if (!d.allFinite()) {
                    lambda *= 10;
                    continue;
                }
                const pixel_parameters q{p.amplitude + d[0], p.phase_ref_rad + d[1],
                                         p.doppler_shift + d[2]};
                const double c = evaluate(q, trial_pred, trial_e);
                if (c <= cost) {
                    const bool small =
                        std::fabs(d[0]) <= 1e-13 * std::fabs(p.amplitude) &&
                        std::fabs(d[1]) <= 1e-13 &&
                        std::fabs(d[2]) <= 1e-11 * (1.0 + std::fabs(p.doppler_shift));
                    converged = small || cost - c <= 1e-14 * cost || c == 0.0;
                    p = q;
                    cost = c;
                    pred.swap(trial_pred);
                    e.swap(trial_e);
                    lambda = std::max(lambda * 0.2, 1e-12);
                    improved = true;
                } else {
                    lambda *= 10;
                }
            }
            if (!improved)
                converged = true; // no step lowers the cost: a minimum to working precision
        }
        if (p.amplitude < 0) {
            p.amplitude = -p.amplitude;
            p.phase_ref_rad += pi;
        }
        return {p, cost, it, converged};
    }

    pixel_model<Sensor, Illumination> full_;
    pixel_model<harmonic_signal<1>, harmonic_signal<1>> fundamental_;
    fit_options options_;
    double step_ = 0.0;
    double drift_scale_ = 1.0; ///< [rad/s] the dw that drifts the phase by 1 rad
    std::vector<double> grid_;
    std::vector<double> basis_; ///< per grid point: n rows of (P, Q)
    std::vector<double> pinv_;  ///< per grid point: the 2 x n least-squares solve
};

} // namespace dtof
