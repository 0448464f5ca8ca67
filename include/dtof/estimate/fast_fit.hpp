#pragma once
// The per-pixel model fit of fit.hpp at sensor rate: the same unknowns, the
// same candidates, the same decisions (ok, ambiguous, not converged), with
// everything that depends only on the plan and the timing computed once.
//
// What changes against pixel_fitter (the reference, which stays the
// definition of the fit and is what this one is tested against):
//  - the model and its Jacobian come from tables (tabulated_model.hpp), exact
//    to ~1e-10, with analytic derivatives instead of central differences of the
//    forward model;
//  - the residual profile over dw, which finds every candidate, runs on a grid
//    five times coarser (the profile is smooth on the scale of the phase drift:
//    0.02 rad per step), and only around its minima on the reference's grid, so
//    that two minima closer than a coarse step are still told apart; with the
//    orthonormalised basis a grid point costs two dot products;
//  - a candidate that cannot explain the data is not refined: its profile
//    minimum, less a bound of what the grid and the harmonics can hide, is
//    already above the accepted cost. The best candidate is always refined;
//  - for a sinusoidal model a candidate is refined by Newton's method on the
//    profile in dw alone (refine_profile), Levenberg-Marquardt on the tables
//    where that does not apply or does not settle.
// Where the tables cannot represent the model (tabulated_pixel_model::exact()
// is false) or a plan has more subframes than the fixed scratch holds, every
// pixel goes to the reference fit.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "fit.hpp"
#include "tabulated_model.hpp"
#include "uncertainty.hpp"

namespace dtof {

template <periodic_signal Sensor, periodic_signal Illumination>
class tabulated_fitter {
    using table = tabulated_pixel_model<Sensor, Illumination>;

  public:
    /// The coarse profile's step, as the phase drift [rad] one step of dw
    /// makes over the spread of the subframe times (the reference's grid: 0.004).
    static constexpr double coarse_drift_step = 0.02;

    tabulated_fitter(const measurement_model<Sensor, Illumination>& model,
                     std::vector<exposure_window> subframes, double reference_time_s,
                     fit_options options = {})
        : reference_(model, subframes, reference_time_s, options), options_(options),
          table_(options.tabulated
                     ? table(reference_.model(), 1.25 * max_shift(model, options) + 1.0)
                     : table(reference_.model())) {
        const std::size_t n = subframes.size();
        fast_ = options.tabulated && table_.exact() && n <= table::max_subframes;
        profile_refinable_ = fast_ && table_.fundamental_only();
        double lo = subframes.front().midpoint_s(), hi = lo;
        for (const auto& w : subframes) {
            lo = std::min(lo, w.midpoint_s());
            hi = std::max(hi, w.midpoint_s());
        }
        const double T = model.exposure_s;
        const double spread =
            std::max({hi - lo, std::fabs(hi - reference_time_s), std::fabs(lo - reference_time_s)});
        drift_scale_ = 1.0 / std::max(spread, 0.5 * T);
        if (!fast_) return;
        // the fine grid: the reference's, point for point
        const double dw_max = max_shift(model, options);
        const std::size_t count = reference_.grid_size();
        count_ = count;
        step_ = 2.0 * dw_max / static_cast<double>(count - 1);
        lo_ = -dw_max;
        fine_.assign(count * n * 2, 0.0);
        seed_.assign(count * 3, 0.0);
        // The bound on what the model's other orders (harmonics, DC) add to the
        // fundamental's residual, per unit of the fitted amplitude, against the
        // fundamental's weakest direction: rho = max H / (min F - max H).
        double H = 0.0, F = std::numeric_limits<double>::infinity();
        std::vector<double> P(n), Q(n);
        for (std::size_t g = 0; g < count; ++g) {
            const double dw = grid(g);
            double pp = 0, pq = 0, qq = 0, other = 0;
            for (std::size_t j = 0; j < n; ++j) {
                const auto f = table_.at(j, 1, dw);
                P[j] = f.c;
                Q[j] = f.s;
                pp += P[j] * P[j];
                pq += P[j] * Q[j];
                qq += Q[j] * Q[j];
                double h = 0.0;
                for (std::size_t k : table_.orders())
                    if (k != 1) {
                        const auto o = table_.at(j, k, dw);
                        h += std::fabs(o.c) + std::fabs(o.s);
                    }
                other += h * h;
            }
            H = std::max(H, std::sqrt(other));
            const double tr = pp + qq, det = pp * qq - pq * pq;
            const double small = 0.5 * (tr - std::sqrt(std::max(tr * tr - 4.0 * det, 0.0)));
            F = std::min(F, std::sqrt(std::max(small, 0.0)));
            // Gram-Schmidt: u = P / |P|, v = (Q - (u.Q) u) / |...|
            const double np = std::sqrt(pp);
            if (!(np > 0)) continue;
            const double uq = pq / np;
            const double nw2 = qq - uq * uq;
            const double nw = nw2 > 1e-24 * qq ? std::sqrt(nw2) : 0.0;
            for (std::size_t j = 0; j < n; ++j) {
                const double u = P[j] / np;
                fine_[(g * n + j) * 2] = u;
                fine_[(g * n + j) * 2 + 1] = nw > 0 ? (Q[j] - uq * u) / nw : 0.0;
            }
            // (alpha, beta) in the orthonormal basis -> (zc, zs) = (a cos phi, a sin phi)
            seed_[3 * g] = 1.0 / np;
            seed_[3 * g + 1] = uq;
            seed_[3 * g + 2] = nw > 0 ? 1.0 / nw : 0.0;
        }
        harmonic_ratio_ = H == 0.0 ? 0.0
                          : F > H  ? H / (F - H)
                                   : std::numeric_limits<double>::infinity();
        // the coarse grid: every stride-th fine point and the last, [subframe][point]
        const double coarse_step =
            std::min(coarse_drift_step / std::max(spread, 1e-12), 0.1 * two_pi / T);
        stride_ = std::max<std::size_t>(1, static_cast<std::size_t>(coarse_step / step_));
        coarse_count_ = (count - 1) / stride_ + 1;
        if ((coarse_count_ - 1) * stride_ != count - 1) ++coarse_count_;
        padded_ = (coarse_count_ + 3) / 4 * 4;
        coarse_.assign(n * 2 * padded_, 0.0);
        for (std::size_t c = 0; c < coarse_count_; ++c) {
            const std::size_t g = fine_index(c);
            for (std::size_t j = 0; j < n; ++j) {
                coarse_[(2 * j) * padded_ + c] = fine_[(g * n + j) * 2];
                coarse_[(2 * j + 1) * padded_ + c] = fine_[(g * n + j) * 2 + 1];
            }
        }
    }

    std::size_t subframe_count() const { return reference_.subframe_count(); }
    /// The model behind the fit; predict() and gradient() are the tables' (the
    /// forward model's where the fit is not tabulated).
    const table& model() const { return table_; }
    /// fit_sigma (uncertainty.hpp) of an estimate of this fit.
    estimate_sigma sigma(const pixel_parameters& estimate, std::span<const double> noise) const;
    /// The fit this one reproduces, also what it falls back to.
    const pixel_fitter<Sensor, Illumination>& reference() const { return reference_; }
    /// False when every pixel goes to the reference fit (see the top of this file).
    bool tabulated() const { return fast_; }

    fit_result fit(std::span<const double> y) const {
        if (!fast_) return reference_.fit(y);
        const std::size_t n = table_.size();
        if (y.size() != n)
            throw domain_error("tabulated_fitter::fit: " + std::to_string(y.size()) +
                               " measurements for " + std::to_string(n) + " subframes");
        fit_result out;
        double energy = 0.0;
        for (double v : y) {
            if (!std::isfinite(v)) return out;
            energy += v * v;
        }
        if (energy == 0.0) return out;

        // 1. the coarse residual profile E - |Q^T y|^2, four points at a time
        thread_local std::vector<double> Rc;
        Rc.resize(padded_);
        for (std::size_t c = 0; c < padded_; c += 4) {
            double a0 = 0, a1 = 0, a2 = 0, a3 = 0, b0 = 0, b1 = 0, b2 = 0, b3 = 0;
            for (std::size_t j = 0; j < n; ++j) {
                const double* u = &coarse_[(2 * j) * padded_ + c];
                const double* v = &coarse_[(2 * j + 1) * padded_ + c];
                const double yj = y[j];
                a0 += u[0] * yj;
                a1 += u[1] * yj;
                a2 += u[2] * yj;
                a3 += u[3] * yj;
                b0 += v[0] * yj;
                b1 += v[1] * yj;
                b2 += v[2] * yj;
                b3 += v[3] * yj;
            }
            Rc[c] = energy - (a0 * a0 + b0 * b0);
            Rc[c + 1] = energy - (a1 * a1 + b1 * b1);
            Rc[c + 2] = energy - (a2 * a2 + b2 * b2);
            Rc[c + 3] = energy - (a3 * a3 + b3 * b3);
        }
        // 2. around every coarse minimum, the fine grid two coarse steps either
        // side: the minima of the reference's profile there, with their neighbours
        constexpr std::size_t max_kept = 16;
        const std::size_t keep = std::min<std::size_t>(
            max_kept, static_cast<std::size_t>(std::max(options_.max_candidates, 0)));
        struct minimum {
            std::size_t g;
            double left, at, right; ///< fine R at g - 1, g, g + 1 (at the ends: at)
        };
        std::array<minimum, max_kept> minima;
        std::size_t kept = 0;
        const std::size_t G = count_, C = coarse_count_;
        std::size_t scanned_to = 0; // fine points below this are done
        auto fine_R = [&](std::size_t g) {
            const double* q = &fine_[g * n * 2];
            double a = 0, b = 0;
            for (std::size_t j = 0; j < n; ++j) {
                a += q[2 * j] * y[j];
                b += q[2 * j + 1] * y[j];
            }
            return energy - (a * a + b * b);
        };
        // the coarse minima as flags, in a loop without branches (a branch per
        // point mispredicts at every minimum), then visited eight flags at a time
        thread_local std::vector<unsigned char> is_min;
        is_min.assign(padded_ + 8, 0);
        is_min[0] = C == 1 || Rc[0] <= Rc[1];
        for (std::size_t c = 1; c + 1 < C; ++c)
            is_min[c] = static_cast<unsigned char>(static_cast<int>(Rc[c] < Rc[c - 1]) &
                                                   static_cast<int>(Rc[c] <= Rc[c + 1]));
        if (C > 1) is_min[C - 1] = Rc[C - 1] < Rc[C - 2];
        for (std::size_t c = 0; c < C && keep > 0; ++c) {
            if (c % 8 == 0) {
                std::uint64_t word;
                std::memcpy(&word, &is_min[c], 8);
                if (word == 0) {
                    c += 7;
                    continue;
                }
            }
            if (!is_min[c]) continue;
            std::size_t first = fine_index(c >= 2 ? c - 2 : 0);
            const std::size_t last = fine_index(std::min(c + 2, C - 1));
            first = std::max(first, scanned_to);
            if (first > last) continue;
            scanned_to = last + 1;
            double previous = first > 0 ? fine_R(first - 1) : 0.0;
            double here = fine_R(first);
            for (std::size_t g = first; g <= last; ++g) {
                const double next = g + 1 < G ? fine_R(g + 1) : 0.0;
                const bool l = g == 0 || here < previous;
                const bool r = g + 1 == G || here <= next;
                if (l && r && (kept < keep || here < minima[kept - 1].at)) {
                    std::size_t at = kept < keep ? kept++ : kept - 1;
                    while (at > 0 && here < minima[at - 1].at) {
                        minima[at] = minima[at - 1];
                        --at;
                    }
                    minima[at] = {g, g > 0 ? previous : here, here, g + 1 < G ? next : here};
                }
                previous = here;
                here = next;
            }
        }

        // 3. refine the candidates that can explain the data
        const double accept = detail::accepted_cost(n, energy, options_);
        const double reach =
            std::sqrt(accept) + harmonic_ratio_ * (std::sqrt(energy) + std::sqrt(accept));
        const double can_explain = reach * reach;
        const double w_g = two_pi * table_.model().illumination_hz;
        const double dw_limit = 2.0 * w_g * options_.max_speed_mps / speed_of_light * (1.0 + 1e-9);
        std::array<detail::fit_candidate, max_kept> found;
        std::size_t found_count = 0;
        bool have_best = false;
        for (std::size_t k = 0; k < kept; ++k) {
            const minimum& m = minima[k];
            const std::size_t g = m.g;
            double dw = grid(g);
            // what the basin may hide below its grid points: the parabola's vertex,
            // less its second difference (a cubic term the parabola does not see)
            double lowest = -std::numeric_limits<double>::infinity();
            if (g > 0 && g + 1 < G) { // parabolic vertex through the three grid points
                const double d = m.left - 2 * m.at + m.right;
                if (d > 0) {
                    dw += 0.5 * step_ * (m.left - m.right) / d;
                    const double e = m.left - m.right;
                    lowest = m.at - e * e / (8.0 * d) - d;
                }
            }
            if (have_best && lowest > can_explain) continue;
            const double* q = &fine_[g * n * 2];
            double alpha = 0, beta = 0;
            for (std::size_t j = 0; j < n; ++j) {
                alpha += q[2 * j] * y[j];
                beta += q[2 * j + 1] * y[j];
            }
            const double zs = beta * seed_[3 * g + 2];
            const double zc = (alpha - seed_[3 * g + 1] * zs) * seed_[3 * g];
            if (!(std::fabs(zc) + std::fabs(zs) > 0)) continue; // no amplitude to start from
            const int edge = g == 0 ? -1 : g + 1 == G ? 1 : 0;
            const profile_outcome by_profile =
                profile_refinable_
                    ? refine_profile(y, dw, grid(edge < 0 ? 0 : g - 1),
                                     grid(edge > 0 ? G - 1 : g + 1), edge, found[found_count])
                    : profile_outcome::failed;
            if (by_profile == profile_outcome::failed)
                found[found_count] = refine(y, {std::hypot(zc, zs), std::atan2(zs, zc), dw});
            if (std::fabs(found[found_count].p.doppler_shift) <= dw_limit) have_best = true;
            ++found_count;
        }
        if (found_count == 0) return out;

        // 4. the reference's decision
        return detail::decide_fit(std::span<detail::fit_candidate>(found.data(), found_count), n,
                                  energy, options_, table_.model().illumination_hz,
                                  [&](const pixel_parameters& p) { return nearly_singular(p); });
    }

  private:
    static double max_shift(const measurement_model<Sensor, Illumination>& model,
                            const fit_options& options) {
        return 2.0 * two_pi * model.illumination_hz * options.max_speed_mps / speed_of_light;
    }
    double grid(std::size_t g) const { return lo_ + step_ * static_cast<double>(g); }
    std::size_t fine_index(std::size_t c) const { return std::min(c * stride_, count_ - 1); }

    bool nearly_singular(const pixel_parameters& p) const {
        std::array<double, table::max_subframes> v;
        std::array<double, 3 * table::max_subframes> J;
        if (!table_.covers(p.doppler_shift)) return true;
        table_.evaluate(p, v.data(), J.data());
        Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
        for (std::size_t j = 0; j < table_.size(); ++j) {
            const Eigen::Vector3d row(J[3 * j] * p.amplitude, J[3 * j + 1],
                                      J[3 * j + 2] * drift_scale_);
            JtJ.noalias() += row * row.transpose();
        }
        return detail::nearly_singular(JtJ);
    }

    /// For a sinusoidal model the amplitude and phase that fit best at a given
    /// dw are a linear least-squares problem, so the fit is a search in dw
    /// alone: Newton's method on the profile R(dw) = |y|^2 - b^T G^-1 b (with
    /// B = [C_1 S_1] of the tables, b = B^T y, G = B^T B), with its first and
    /// second derivatives from the tables. The minimum of R in the grid's basin
    /// [lo, hi] is the minimum Levenberg-Marquardt reaches in (a, phi, dw), in
    /// three to four evaluations instead of about seven, none with sin or cos.
    /// `failed` where Newton does not settle inside the basin (R not convex
    /// there): then Levenberg-Marquardt refines. A minimum at an end of the grid
    /// (`edge` -1 or 1) whose profile still falls outwards has its minimum
    /// outside the admissible range, where Levenberg-Marquardt goes too: it is
    /// returned as such (`outside`, dw beyond the range, never a solution).
    enum class profile_outcome { settled, outside, failed };
    profile_outcome refine_profile(std::span<const double> y, double dw, double lo, double hi,
                                   int edge, detail::fit_candidate& out) const {
        const std::size_t n = table_.size();
        std::array<double, table::max_subframes> c, s, dc, ds, d2c, d2s;
        double z0 = 0, z1 = 0;
        // R' and R'' at w, and z = G^-1 b there
        auto profile = [&](double w, double& d1, double& d2) {
            table_.fundamental(w, c.data(), s.data(), dc.data(), ds.data(), d2c.data(), d2s.data());
            double b0 = 0, b1 = 0, p0 = 0, p1 = 0, q0 = 0, q1 = 0; // b, b', b''
            double gcc = 0, gcs = 0, gss = 0;                      // G
            double hcc = 0, hcs = 0, hss = 0;                      // G'
            double kcc = 0, kcs = 0, kss = 0;                      // G''
            for (std::size_t j = 0; j < n; ++j) {
                const double yj = y[j];
                b0 += c[j] * yj;
                b1 += s[j] * yj;
                p0 += dc[j] * yj;
                p1 += ds[j] * yj;
                q0 += d2c[j] * yj;
                q1 += d2s[j] * yj;
                gcc += c[j] * c[j];
                gcs += c[j] * s[j];
                gss += s[j] * s[j];
                hcc += 2 * c[j] * dc[j];
                hcs += dc[j] * s[j] + c[j] * ds[j];
                hss += 2 * s[j] * ds[j];
                kcc += 2 * (d2c[j] * c[j] + dc[j] * dc[j]);
                kcs += d2c[j] * s[j] + 2 * dc[j] * ds[j] + c[j] * d2s[j];
                kss += 2 * (d2s[j] * s[j] + ds[j] * ds[j]);
            }
            const double det = gcc * gss - gcs * gcs;
            if (!(det > 1e-24 * gcc * gss)) return false;
            const double r = 1.0 / det;
            z0 = (gss * b0 - gcs * b1) * r;
            z1 = (gcc * b1 - gcs * b0) * r;
            // z' = G^-1 (b' - G' z)
            const double u0 = p0 - (hcc * z0 + hcs * z1), u1 = p1 - (hcs * z0 + hss * z1);
            const double y0 = (gss * u0 - gcs * u1) * r, y1 = (gcc * u1 - gcs * u0) * r;
            // R' = -(2 b'.z - z G' z); R'' its derivative
            const double zGz = hcc * z0 * z0 + 2 * hcs * z0 * z1 + hss * z1 * z1;
            const double zGy = hcc * z0 * y0 + hcs * (z0 * y1 + z1 * y0) + hss * z1 * y1;
            const double zKz = kcc * z0 * z0 + 2 * kcs * z0 * z1 + kss * z1 * z1;
            d1 = -(2 * (p0 * z0 + p1 * z1) - zGz);
            d2 = -(2 * (q0 * z0 + q1 * z1) + 2 * (p0 * y0 + p1 * y1) - 2 * zGy - zKz);
            return std::isfinite(d1) && std::isfinite(d2);
        };
        double w = dw, previous = 0.0;
        for (int it = 1; it <= 8; ++it) {
            double d1 = 0, d2 = 0;
            if (!profile(w, d1, d2)) return profile_outcome::failed;
            if (it == 1 && edge != 0 && d1 * edge < 0) {
                out = {{std::hypot(z0, z1), std::atan2(z1, z0), 2.0 * edge * std::fabs(w)},
                       std::numeric_limits<double>::infinity(),
                       0,
                       false};
                return profile_outcome::outside;
            }
            if (!(d2 > 0)) return profile_outcome::failed;
            const double step = -d1 / d2;
            const double scale = 1.0 + std::fabs(w);
            // Newton converges quadratically at a simple minimum. Steps that
            // shrink slowly mean a flat minimum (two solutions about to merge),
            // where a small derivative is no sign of being there: Levenberg-
            // Marquardt decides those, as in the reference.
            if (it > 1 && std::fabs(step) > 0.5 * std::fabs(previous))
                return profile_outcome::failed;
            if (std::fabs(step) <= 1e-11 * scale) {
                if (it > 1 && std::fabs(previous) > 1e-4 * scale) return profile_outcome::failed;
                double cost = 0;
                for (std::size_t j = 0; j < n; ++j) {
                    const double e = y[j] - (c[j] * z0 + s[j] * z1);
                    cost += e * e;
                }
                out = {{std::hypot(z0, z1), std::atan2(z1, z0), w}, cost, it, true};
                return out.p.amplitude > 0 ? profile_outcome::settled : profile_outcome::failed;
            }
            w += step;
            previous = step;
            if (!(w >= lo && w <= hi)) return profile_outcome::failed;
        }
        return profile_outcome::failed;
    }

    /// Solves (A + lambda diag(A)) d = b for a symmetric 3 x 3 A by Cholesky;
    /// false where the damped matrix is not positive definite.
    static bool solve3(const std::array<double, 6>& A, double lambda,
                       const std::array<double, 3>& b, std::array<double, 3>& d) {
        const double a00 = A[0] * (1 + lambda), a11 = A[3] * (1 + lambda),
                     a22 = A[5] * (1 + lambda);
        // three square roots and three divisions on the critical path, not nine
        if (!(a00 > 0)) return false;
        const double r0 = 1.0 / std::sqrt(a00);
        const double l10 = A[1] * r0, l20 = A[2] * r0;
        const double s11 = a11 - l10 * l10;
        if (!(s11 > 0)) return false;
        const double r1 = 1.0 / std::sqrt(s11);
        const double l21 = (A[4] - l20 * l10) * r1;
        const double s22 = a22 - l20 * l20 - l21 * l21;
        if (!(s22 > 0)) return false;
        const double r2 = 1.0 / std::sqrt(s22);
        const double z0 = b[0] * r0, z1 = (b[1] - l10 * z0) * r1,
                     z2 = (b[2] - l20 * z0 - l21 * z1) * r2;
        d[2] = z2 * r2;
        d[1] = (z1 - l21 * d[2]) * r1;
        d[0] = (z0 - l10 * d[1] - l20 * d[2]) * r0;
        return std::isfinite(d[0]) && std::isfinite(d[1]) && std::isfinite(d[2]);
    }

    /// Levenberg-Marquardt on the tables from a profile seed, with the
    /// reference's damping and stopping rules. A step below the stopping
    /// threshold that does not lower the cost ends it at once (the reference
    /// first tries 16 dampings, to the same end); a step that leaves the tables
    /// is not taken.
    detail::fit_candidate refine(std::span<const double> y, pixel_parameters p) const {
        const std::size_t n = table_.size();
        std::array<double, table::max_subframes> buffers[2];       // the first n filled
        std::array<double, 3 * table::max_subframes> jacobians[2]; // by evaluate()
        int current = 0;
        auto evaluate = [&](const pixel_parameters& q, int k) {
            table_.evaluate(q, buffers[k].data(), jacobians[k].data());
            double c = 0;
            for (std::size_t j = 0; j < n; ++j) {
                const double e = y[j] - buffers[k][j];
                c += e * e;
            }
            return c;
        };
        if (!table_.covers(p.doppler_shift))
            return {p, std::numeric_limits<double>::infinity(), 0, false};
        double cost = evaluate(p, current);
        double lambda = 1e-3;
        int it = 0;
        bool converged = false;
        for (; it < options_.max_iterations && !converged; ++it) {
            std::array<double, 6> A{}; // JtJ: 00 01 02 11 12 22
            std::array<double, 3> b{}; // Jt e
            const double* J = jacobians[current].data();
            const double* pred = buffers[current].data();
            for (std::size_t j = 0; j < n; ++j) {
                const double g0 = J[3 * j], g1 = J[3 * j + 1], g2 = J[3 * j + 2];
                const double e = y[j] - pred[j];
                A[0] += g0 * g0;
                A[1] += g0 * g1;
                A[2] += g0 * g2;
                A[3] += g1 * g1;
                A[4] += g1 * g2;
                A[5] += g2 * g2;
                b[0] += g0 * e;
                b[1] += g1 * e;
                b[2] += g2 * e;
            }
            bool improved = false;
            for (int tries = 0; tries < 16 && !improved; ++tries) {
                std::array<double, 3> d{};
                const bool solved = solve3(A, lambda, b, d);
                const pixel_parameters q{p.amplitude + d[0], p.phase_ref_rad + d[1],
                                         p.doppler_shift + d[2]};
                const bool small = solved && std::fabs(d[0]) <= 1e-13 * std::fabs(p.amplitude) &&
                                   std::fabs(d[1]) <= 1e-13 &&
                                   std::fabs(d[2]) <= 1e-11 * (1.0 + std::fabs(p.doppler_shift));
                if (!solved || !table_.covers(q.doppler_shift)) {
                    lambda *= 10;
                    continue;
                }
                const double c = evaluate(q, 1 - current);
                if (c <= cost) {
                    converged = small || cost - c <= 1e-14 * cost || c == 0.0;
                    p = q;
                    cost = c;
                    current = 1 - current;
                    lambda = std::max(lambda * 0.2, 1e-12);
                    improved = true;
                } else if (small) {
                    converged = true; // at the rounding floor: the step only adds noise
                    break;
                } else {
                    lambda *= 10;
                }
            }
            if (!improved) converged = true; // no step lowers the cost
        }
        if (p.amplitude < 0) {
            p.amplitude = -p.amplitude;
            p.phase_ref_rad += pi;
        }
        return {p, cost, it, converged};
    }

    pixel_fitter<Sensor, Illumination> reference_;
    fit_options options_;
    table table_;
    bool fast_ = false;
    bool profile_refinable_ = false; ///< refine_profile() applies: a sinusoidal model
    double drift_scale_ = 1.0;
    std::size_t count_ = 0, stride_ = 1, coarse_count_ = 0, padded_ = 0;
    double step_ = 0.0, lo_ = 0.0;
    double harmonic_ratio_ = 0.0;
    /// per fine grid point and subframe: the orthonormal basis (u, v) of the fundamental
    std::vector<double> fine_;
    std::vector<double> coarse_; ///< [subframe][u, v][coarse point], padded to 4
    std::vector<double> seed_;   ///< per fine point: 1/|P|, u.Q, 1/|w| (back to a cos, a sin)
};

template <periodic_signal Sensor, periodic_signal Illumination>
estimate_sigma tabulated_fitter<Sensor, Illumination>::sigma(const pixel_parameters& estimate,
                                                             std::span<const double> noise) const {
    return fit_sigma(table_, estimate, noise);
}

/// fit_sigma (uncertainty.hpp) on the tables: one evaluation for every
/// subframe's Jacobian row, analytic in phi and dw.
template <periodic_signal Sensor, periodic_signal Illumination>
estimate_sigma fit_sigma(const tabulated_pixel_model<Sensor, Illumination>& model,
                         const pixel_parameters& estimate, std::span<const double> sigma) {
    using table = tabulated_pixel_model<Sensor, Illumination>;
    if (!model.exact() || model.size() > table::max_subframes ||
        !model.covers(estimate.doppler_shift) || !std::isfinite(estimate.amplitude) ||
        !std::isfinite(estimate.phase_ref_rad))
        return fit_sigma(model.forward(), estimate, sigma);
    std::array<double, table::max_subframes> v;
    std::array<double, 3 * table::max_subframes> J;
    model.evaluate(estimate, v.data(), J.data());
    return detail::fit_sigma_of_rows(
        model.size(),
        [&](std::size_t j) {
            return std::array<double, 3>{J[3 * j], J[3 * j + 1], J[3 * j + 2]};
        },
        estimate, sigma, model.model().illumination_hz);
}

} // namespace dtof
