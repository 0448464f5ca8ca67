#pragma once
// A truncated Fourier series in a phase, f(phi) = a_0 + sum_{n=1}^{K} (a_n cos n phi + b_n sin n
// phi), fitted by weighted least squares to samples of a periodic quantity. Both calibrations
// describe functions of a wrapped phase, so a periodic basis is the natural one: it is continuous
// across 0 = 2 pi, where a polynomial is not.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "../core/constants.hpp"
#include "../estimate/phase.hpp"
#include "error.hpp"

namespace dtof {

/// The angle wrapped into [-pi, pi): the signed difference of two phases.
inline double wrap_signed(double phi) {
    return wrap_phase(phi + pi) - pi;
}

class fourier_series {
  public:
    fourier_series() = default;
    /// a_0, then a_n (cosine) and b_n (sine) for n = 1 .. K.
    fourier_series(double mean, std::vector<double> cosine, std::vector<double> sine)
        : mean_(mean), cosine_(std::move(cosine)), sine_(std::move(sine)) {
        if (cosine_.size() != sine_.size())
            throw calibration_error("fourier_series: " + std::to_string(cosine_.size()) +
                                    " cosine and " + std::to_string(sine_.size()) +
                                    " sine coefficients; expected the same number");
    }

    int order() const { return static_cast<int>(cosine_.size()); }
    double mean() const { return mean_; }
    const std::vector<double>& cosine() const { return cosine_; }
    const std::vector<double>& sine() const { return sine_; }

    /// f(phi).
    double value(double phi) const {
        double v = mean_;
        for_each_harmonic(
            phi, [&](std::size_t i, double c, double s) { v += cosine_[i] * c + sine_[i] * s; });
        return v;
    }
    /// df/dphi.
    double slope(double phi) const {
        double d = 0.0;
        for_each_harmonic(phi, [&](std::size_t i, double c, double s) {
            const double n = static_cast<double>(i + 1);
            d += n * (sine_[i] * c - cosine_[i] * s);
        });
        return d;
    }

    /// Weighted least-squares fit of order `order` to (phase, value) samples.
    /// Needs at least 2 K + 1 samples and no gap in the sampled phases wider
    /// than pi / K: a series of order K is free to swing inside a larger gap.
    /// `weights` (inverse variances) may be empty for equal weights.
    static fourier_series fit(std::span<const double> phases, std::span<const double> values,
                              int order, std::span<const double> weights = {}) {
        const std::size_t count = phases.size();
        if (order < 0)
            throw calibration_error("fourier_series::fit: order " + std::to_string(order) +
                                    " is negative; expected 0 or more harmonics");
        if (values.size() != count || (!weights.empty() && weights.size() != count))
            throw calibration_error("fourier_series::fit: " + std::to_string(count) + " phases, " +
                                    std::to_string(values.size()) + " values and " +
                                    std::to_string(weights.size()) +
                                    " weights; expected equal counts (weights may be empty)");
        const std::size_t K = static_cast<std::size_t>(order), unknowns = 2 * K + 1;
        if (count < unknowns)
            throw calibration_error("fourier_series::fit: " + std::to_string(count) +
                                    " samples cannot determine " + std::to_string(unknowns) +
                                    " coefficients of a series of order " + std::to_string(order) +
                                    "; sweep more phases or lower the order");
        if (order > 0) {
            const double gap = largest_gap(phases);
            if (gap > pi / static_cast<double>(order) * (1.0 + 1e-9))
                throw calibration_error(
                    "fourier_series::fit: the sampled phases leave a gap of " +
                    std::to_string(gap) + " rad; a series of order " + std::to_string(order) +
                    " needs samples at least every " + std::to_string(pi / order) +
                    " rad around the circle (sweep the whole phase range or lower the order)");
        }
        Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(unknowns),
                                                       static_cast<Eigen::Index>(unknowns));
        Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(unknowns));
        Eigen::VectorXd basis(static_cast<Eigen::Index>(unknowns));
        for (std::size_t j = 0; j < count; ++j) {
            const double w = weights.empty() ? 1.0 : weights[j];
            if (!std::isfinite(phases[j]) || !std::isfinite(values[j]) || !std::isfinite(w) ||
                w < 0)
                throw calibration_error("fourier_series::fit: sample " + std::to_string(j) +
                                        " has a non-finite phase, value or weight");
            fill_basis(phases[j], K, basis);
            normal.selfadjointView<Eigen::Lower>().rankUpdate(basis, w);
            rhs += (w * values[j]) * basis;
        }
        const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal.selfadjointView<Eigen::Lower>());
        const Eigen::VectorXd d = ldlt.vectorD().cwiseAbs();
        if (ldlt.info() != Eigen::Success || !(d.minCoeff() > 1e-12 * d.maxCoeff()))
            throw calibration_error("fourier_series::fit: the samples do not determine a "
                                    "series of order " +
                                    std::to_string(order) +
                                    " (weights zero or phases bunched); sweep more phases");
        const Eigen::VectorXd x = ldlt.solve(rhs);
        std::vector<double> a(K), b(K);
        for (std::size_t n = 0; n < K; ++n) {
            a[n] = x[static_cast<Eigen::Index>(1 + 2 * n)];
            b[n] = x[static_cast<Eigen::Index>(2 + 2 * n)];
        }
        return fourier_series(x[0], std::move(a), std::move(b));
    }

    /// Largest empty arc [rad] between consecutive sampled phases on the circle.
    static double largest_gap(std::span<const double> phases) {
        if (phases.empty()) return two_pi;
        std::vector<double> p(phases.size());
        std::transform(phases.begin(), phases.end(), p.begin(),
                       [](double x) { return wrap_phase(x); });
        std::sort(p.begin(), p.end());
        double gap = p.front() + two_pi - p.back();
        for (std::size_t i = 1; i < p.size(); ++i)
            gap = std::max(gap, p[i] - p[i - 1]);
        return gap;
    }

  private:
    // cos(n phi), sin(n phi) by rotation from one sincos: accurate to ~n ulp.
    template <class F>
    void for_each_harmonic(double phi, F&& f) const {
        const double c1 = std::cos(phi), s1 = std::sin(phi);
        double c = c1, s = s1;
        for (std::size_t i = 0; i < cosine_.size(); ++i) {
            f(i, c, s);
            const double cn = c * c1 - s * s1;
            s = s * c1 + c * s1;
            c = cn;
        }
    }
    static void fill_basis(double phi, std::size_t K, Eigen::VectorXd& basis) {
        basis[0] = 1.0;
        const double c1 = std::cos(phi), s1 = std::sin(phi);
        double c = c1, s = s1;
        for (std::size_t n = 0; n < K; ++n) {
            basis[static_cast<Eigen::Index>(1 + 2 * n)] = c;
            basis[static_cast<Eigen::Index>(2 + 2 * n)] = s;
            const double cn = c * c1 - s * s1;
            s = s * c1 + c * s1;
            c = cn;
        }
    }

    double mean_ = 0.0;
    std::vector<double> cosine_, sine_;
};

} // namespace dtof
