#pragma once
// A pixel model (pixel_model.hpp) evaluated from tables instead of the
// forward model, for the fast fit (fast_fit.hpp) and its uncertainty.
//
// Why it is exact: the received harmonic n carries the phase n phi(t_ref) and
// the Doppler shift n dw, and every product term of `correlate` is linear in
// cos(n phi) and sin(n phi) once dw is fixed. So
//
//     A - B of subframe j = a sum_{n=0..N} C_jn(dw) cos(n phi) + S_jn(dw) sin(n phi),
//
// N the illumination's harmonic count (n = 0: its DC level against the
// sensor's own leak). C and S depend on the plan and the timing, not on the
// pixel: they are tabulated once, on a grid of dw fine enough that a cubic
// Hermite interpolant is accurate to ~1e-10 of the signal, and their dw
// derivatives with them. The coefficients at each node are the discrete
// Fourier transform of the exact model over 2N + 1 phases, which is exact for
// a series of N harmonics in phi.
//
// The tables are checked against the forward model where the interpolation
// error is largest (between nodes) at construction; `exact()` says whether they
// pass, and a fitter falls back to the forward model where they do not (a signal
// model that is not linear in cos(n phi), sin(n phi)).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "pixel_model.hpp"

namespace dtof {

template <periodic_signal Sensor, periodic_signal Illumination>
class tabulated_pixel_model {
  public:
    /// Relative accuracy the tables are held to (of the largest |A - B| per unit a).
    static constexpr double tolerance = 1e-9;

    /// No tables: every call goes to the forward model (exact() is false).
    explicit tabulated_pixel_model(const pixel_model<Sensor, Illumination>& exact)
        : exact_(exact) {}

    /// Tables covering dw in [-max_shift_rad_s, max_shift_rad_s].
    tabulated_pixel_model(const pixel_model<Sensor, Illumination>& exact, double max_shift_rad_s)
        : exact_(exact) {
        const std::size_t n = exact.size();
        const double T = exact.model().exposure_s;
        const double t_ref = exact.reference_time_s();
        orders_ = exact.model().illumination.harmonic_count() + 1; // n = 0 .. N
        // the longest lever arm of dw on any phase: any instant of any window from t_ref
        double tau = 0.5 * T;
        for (const auto& w : exact.subframes())
            tau = std::max(
                {tau, std::fabs(w.start_s - t_ref), std::fabs(w.start_s + w.exposure_s - t_ref)});
        const double harmonics = static_cast<double>(std::max<std::size_t>(orders_ - 1, 1));
        // Hermite error ~ (h tau n)^4 / 384 of the signal: 0.01 rad per node keeps it ~3e-11
        double h = 0.01 / (harmonics * tau);
        const double span = 2.0 * max_shift_rad_s;
        constexpr std::size_t max_nodes = 65'536;
        std::size_t nodes = static_cast<std::size_t>(std::ceil(span / h)) + 1;
        nodes = std::clamp<std::size_t>(nodes, 9, max_nodes);
        h = span / static_cast<double>(nodes - 1);
        // two more nodes at each end, for the derivative stencil
        lo_ = -max_shift_rad_s - 2.0 * h;
        step_ = h;
        nodes_ = nodes + 4;
        hi_ = lo_ + step_ * static_cast<double>(nodes_ - 1);
        stride_ = n * orders_ * 2;
        values_.assign(nodes_ * stride_, 0.0);
        slopes_.assign(nodes_ * stride_, 0.0);
        const std::size_t M = 2 * orders_ - 1; // phases sampled per dw
        std::vector<double> f(M);
        std::vector<double> cos_table(M * orders_), sin_table(M * orders_);
        for (std::size_t m = 0; m < M; ++m)
            for (std::size_t k = 0; k < orders_; ++k) {
                const double x = two_pi * static_cast<double>(m * k) / static_cast<double>(M);
                cos_table[m * orders_ + k] = std::cos(x);
                sin_table[m * orders_ + k] = std::sin(x);
            }
        for (std::size_t g = 0; g < nodes_; ++g) {
            const double dw = node(g);
            for (std::size_t j = 0; j < n; ++j) {
                for (std::size_t m = 0; m < M; ++m)
                    f[m] = exact.predict(
                        j, {1.0, two_pi * static_cast<double>(m) / static_cast<double>(M), dw});
                double* out = &values_[g * stride_ + j * orders_ * 2];
                for (std::size_t k = 0; k < orders_; ++k) {
                    double c = 0.0, s = 0.0;
                    for (std::size_t m = 0; m < M; ++m) {
                        c += f[m] * cos_table[m * orders_ + k];
                        s += f[m] * sin_table[m * orders_ + k];
                    }
                    const double norm = (k == 0 ? 1.0 : 2.0) / static_cast<double>(M);
                    out[2 * k] = c * norm;
                    out[2 * k + 1] = k == 0 ? 0.0 : s * norm;
                }
            }
        }
        // slopes by the fourth-order central difference (one-sided at the ends)
        for (std::size_t g = 0; g < nodes_; ++g)
            for (std::size_t e = 0; e < stride_; ++e) {
                auto v = [&](std::size_t k) { return values_[k * stride_ + e]; };
                double d;
                if (g >= 2 && g + 2 < nodes_)
                    d = (v(g - 2) - 8.0 * v(g - 1) + 8.0 * v(g + 1) - v(g + 2)) / (12.0 * step_);
                else if (g < 2)
                    d = (-25.0 * v(g) + 48.0 * v(g + 1) - 36.0 * v(g + 2) + 16.0 * v(g + 3) -
                         3.0 * v(g + 4)) /
                        (12.0 * step_);
                else
                    d = (25.0 * v(g) - 48.0 * v(g - 1) + 36.0 * v(g - 2) - 16.0 * v(g - 3) +
                         3.0 * v(g - 4)) /
                        (12.0 * step_);
                slopes_[g * stride_ + e] = d;
            }
        // the orders that carry anything (a pure sinusoid: n = 1 only). The DFT
        // leaves rounding (~1e-16 of the largest coefficient) in orders the model
        // does not have; those are dropped (check() below still holds the tables
        // to the forward model).
        double largest = 0.0;
        for (double v : values_)
            largest = std::max(largest, std::fabs(v));
        const double rounding = 1e-12 * largest;
        for (std::size_t k = 0; k < orders_; ++k) {
            bool any = false;
            for (std::size_t g = 0; g < nodes_ && !any; ++g)
                for (std::size_t j = 0; j < n && !any; ++j)
                    any = std::fabs(values_[g * stride_ + j * orders_ * 2 + 2 * k]) > rounding ||
                          std::fabs(values_[g * stride_ + j * orders_ * 2 + 2 * k + 1]) > rounding;
            if (any) active_.push_back(k);
        }
        check();
    }

    /// The tables reproduce the forward model to `tolerance` between their nodes.
    bool exact() const { return exact_tables_; }
    /// Largest table error found by the check, relative to the largest signal.
    double table_error() const { return table_error_; }
    std::size_t size() const { return exact_.size(); }
    const measurement_model<Sensor, Illumination>& model() const { return exact_.model(); }
    const pixel_model<Sensor, Illumination>& forward() const { return exact_; }
    /// dw is inside the tables (the interpolation needs two nodes either side).
    bool covers(double dw) const { return dw >= lo_ + 2.0 * step_ && dw <= hi_ - 2.0 * step_; }
    /// The harmonic orders n of phi the model has (0 for DC).
    const std::vector<std::size_t>& orders() const { return active_; }

    /// C_jn(dw), S_jn(dw) and their dw derivatives, interpolated.
    struct coefficients {
        double c, s, dc, ds;
    };
    coefficients at(std::size_t j, std::size_t order, double dw) const {
        const locator l = locate(dw);
        const std::size_t e = j * orders_ * 2 + 2 * order;
        coefficients out{};
        interpolate(l, e, out.c, out.dc);
        interpolate(l, e + 1, out.s, out.ds);
        return out;
    }

    /// The fundamental's C_j1, S_j1 (`c`, `s`) of every subframe at dw with
    /// their first and second dw derivatives, for the fit's profile in dw alone.
    /// Only for a model whose tables hold the fundamental alone (fundamental_only()).
    void fundamental(double dw, double* c, double* s, double* dc, double* ds, double* d2c,
                     double* d2s) const {
        const locator l = locate(dw);
        const double u = (dw - lo_) / step_ - static_cast<double>(l.g);
        // the Hermite basis's second derivative (per unit dw squared)
        const double e00 = (12 * u - 6) / (step_ * step_), e10 = (6 * u - 4) / step_, e01 = -e00,
                     e11 = (6 * u - 2) / step_;
        const std::size_t n = exact_.size();
        for (std::size_t j = 0; j < n; ++j) {
            const std::size_t e = j * orders_ * 2 + 2;
            interpolate(l, e, c[j], dc[j]);
            interpolate(l, e + 1, s[j], ds[j]);
            const double* v0 = &values_[l.g * stride_ + e];
            const double* v1 = &values_[(l.g + 1) * stride_ + e];
            const double* s0 = &slopes_[l.g * stride_ + e];
            const double* s1 = &slopes_[(l.g + 1) * stride_ + e];
            d2c[j] = e00 * v0[0] + e10 * s0[0] + e01 * v1[0] + e11 * s1[0];
            d2s[j] = e00 * v0[1] + e10 * s0[1] + e01 * v1[1] + e11 * s1[1];
        }
    }
    /// The model is a sinusoid in phi: the tables hold the fundamental alone.
    bool fundamental_only() const { return active_.size() == 1 && active_[0] == 1; }

    /// Expected A - B of every subframe (`value`, size()) and, if `jacobian`
    /// is not null, its rows d/d(a, phi, dw) (3 per subframe). dw must be covered.
    void evaluate(const pixel_parameters& p, double* value, double* jacobian) const {
        const locator l = locate(p.doppler_shift);
        const std::size_t n = exact_.size();
        if (fundamental_only()) {
            const double c1 = std::cos(p.phase_ref_rad), s1 = std::sin(p.phase_ref_rad);
            for (std::size_t j = 0; j < n; ++j) {
                const std::size_t e = j * orders_ * 2 + 2;
                double c, dc, s, ds;
                interpolate(l, e, c, dc);
                interpolate(l, e + 1, s, ds);
                const double v = c * c1 + s * s1;
                value[j] = p.amplitude * v;
                if (jacobian) {
                    jacobian[3 * j] = v;
                    jacobian[3 * j + 1] = p.amplitude * (s * c1 - c * s1);
                    jacobian[3 * j + 2] = p.amplitude * (dc * c1 + ds * s1);
                }
            }
            return;
        }
        // cos(k phi), sin(k phi) by the angle-addition recurrence
        std::array<double, max_orders> ck, sk; // filled up to `top`, no further read
        const std::size_t top = active_.empty() ? 0 : active_.back();
        const double c1 = std::cos(p.phase_ref_rad), s1 = std::sin(p.phase_ref_rad);
        ck[0] = 1.0;
        sk[0] = 0.0;
        for (std::size_t k = 1; k <= top; ++k) {
            ck[k] = ck[k - 1] * c1 - sk[k - 1] * s1;
            sk[k] = sk[k - 1] * c1 + ck[k - 1] * s1;
        }
        for (std::size_t j = 0; j < n; ++j) {
            double v = 0.0, dphi = 0.0, ddw = 0.0;
            for (std::size_t k : active_) {
                const std::size_t e = j * orders_ * 2 + 2 * k;
                double c, dc, s, ds;
                interpolate(l, e, c, dc);
                interpolate(l, e + 1, s, ds);
                v += c * ck[k] + s * sk[k];
                dphi += static_cast<double>(k) * (s * ck[k] - c * sk[k]);
                ddw += dc * ck[k] + ds * sk[k];
            }
            value[j] = p.amplitude * v;
            if (jacobian) {
                jacobian[3 * j] = v;
                jacobian[3 * j + 1] = p.amplitude * dphi;
                jacobian[3 * j + 2] = p.amplitude * ddw;
            }
        }
    }

    /// The pixel_model interface (fit_sigma): the forward model outside the tables.
    double predict(std::size_t j, const pixel_parameters& p) const {
        if (!exact_tables_ || !covers(p.doppler_shift) || exact_.size() > max_subframes)
            return exact_.predict(j, p);
        std::array<double, max_subframes> v{};
        evaluate(p, v.data(), nullptr);
        return v[j];
    }
    std::array<double, 3> gradient(std::size_t j, const pixel_parameters& p, double value) const {
        if (!exact_tables_ || !covers(p.doppler_shift) || exact_.size() > max_subframes)
            return exact_.gradient(j, p, value);
        std::array<double, max_subframes> v{};
        std::array<double, 3 * max_subframes> jac{};
        evaluate(p, v.data(), jac.data());
        return {jac[3 * j], jac[3 * j + 1], jac[3 * j + 2]};
    }

    /// Subframes and harmonic orders the fixed-size scratch of evaluate() holds.
    static constexpr std::size_t max_subframes = 32;
    static constexpr std::size_t max_orders = 64;

  private:
    struct locator {
        std::size_t g;             ///< left node
        double h00, h10, h01, h11; ///< Hermite basis (the slope terms times the step)
        double d00, d10, d01, d11; ///< its derivative per unit dw
    };
    double node(std::size_t g) const { return lo_ + step_ * static_cast<double>(g); }
    locator locate(double dw) const {
        const double t = (dw - lo_) / step_;
        const double fl = std::clamp(std::floor(t), 0.0, static_cast<double>(nodes_ - 2));
        const double u = t - fl, u2 = u * u, u3 = u2 * u;
        locator l;
        l.g = static_cast<std::size_t>(fl);
        l.h00 = 2 * u3 - 3 * u2 + 1;
        l.h10 = (u3 - 2 * u2 + u) * step_;
        l.h01 = -2 * u3 + 3 * u2;
        l.h11 = (u3 - u2) * step_;
        l.d00 = (6 * u2 - 6 * u) / step_;
        l.d10 = 3 * u2 - 4 * u + 1;
        l.d01 = (-6 * u2 + 6 * u) / step_;
        l.d11 = 3 * u2 - 2 * u;
        return l;
    }
    void interpolate(const locator& l, std::size_t e, double& value, double& slope) const {
        const double f0 = values_[l.g * stride_ + e], f1 = values_[(l.g + 1) * stride_ + e];
        const double s0 = slopes_[l.g * stride_ + e], s1 = slopes_[(l.g + 1) * stride_ + e];
        value = l.h00 * f0 + l.h10 * s0 + l.h01 * f1 + l.h11 * s1;
        slope = l.d00 * f0 + l.d10 * s0 + l.d01 * f1 + l.d11 * s1;
    }

    /// Compares the tables with the forward model midway between nodes spread
    /// over the whole range, at phases that exercise every order.
    void check() {
        exact_tables_ = false;
        const std::size_t n = exact_.size();
        if (n > max_subframes || (active_.empty() ? 0 : active_.back()) >= max_orders) return;
        double scale = 0.0, worst = 0.0;
        std::array<double, max_subframes> v{};
        constexpr int probes = 97;
        for (int i = 0; i < probes; ++i) {
            const double x = (static_cast<double>(i) + 0.5) / probes;
            const std::size_t g = 2 + static_cast<std::size_t>(x * static_cast<double>(nodes_ - 5));
            const double dw = node(g) + 0.5 * step_;
            const pixel_parameters p{1.0, 0.37 + 2.1 * static_cast<double>(i), dw};
            evaluate(p, v.data(), nullptr);
            for (std::size_t j = 0; j < n; ++j) {
                const double e = exact_.predict(j, p);
                scale = std::max(scale, std::fabs(e));
                worst = std::max(worst, std::fabs(e - v[j]));
            }
        }
        table_error_ = scale > 0 ? worst / scale : (worst == 0 ? 0.0 : 1.0);
        exact_tables_ = scale > 0 && table_error_ <= tolerance;
    }

    pixel_model<Sensor, Illumination> exact_;
    std::size_t orders_ = 0, nodes_ = 0, stride_ = 0;
    double lo_ = 0.0, hi_ = 0.0, step_ = 1.0;
    std::vector<double> values_, slopes_; ///< [node][subframe][order][cos, sin]
    std::vector<std::size_t> active_;
    bool exact_tables_ = false;
    double table_error_ = 1.0;
};

} // namespace dtof
