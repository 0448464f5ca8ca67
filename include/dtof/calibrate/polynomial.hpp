#pragma once
// A polynomial in a phase on [0, 2 pi), the model of Lindner and Kolb (2006)
// that the paper uses for the phase response ("a fifth-order polynomial").
// It is held in the Legendre basis of x = phi / pi - 1 in [-1, 1), so that
// high orders stay well conditioned, and fitted by Householder QR.
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/QR>

#include "../core/constants.hpp"
#include "error.hpp"

namespace dtof {

class phase_polynomial {
  public:
    phase_polynomial() = default;
    /// Legendre coefficients c_0 .. c_N of x = phi / pi - 1.
    explicit phase_polynomial(std::vector<double> legendre) : c_(std::move(legendre)) {}

    int degree() const { return static_cast<int>(c_.size()) - 1; }
    const std::vector<double>& legendre() const { return c_; }

    /// p(phi); phi is used as given (not wrapped): the domain is [0, 2 pi).
    double operator()(double phi) const {
        const double x = phi / pi - 1.0;
        double p_prev = 1.0, p = x, sum = c_.empty() ? 0.0 : c_[0];
        if (c_.size() > 1) sum += c_[1] * x;
        for (std::size_t n = 1; n + 1 < c_.size(); ++n) {
            const double nd = static_cast<double>(n);
            const double p_next = ((2 * nd + 1) * x * p - nd * p_prev) / (nd + 1);
            p_prev = p;
            p = p_next;
            sum += c_[n + 1] * p;
        }
        return sum;
    }

    /// Least-squares fit of degree `degree` to (phase, value) samples.
    static phase_polynomial fit(std::span<const double> phases, std::span<const double> values,
                                int degree) {
        const std::size_t count = phases.size();
        if (degree < 0)
            throw calibration_error("phase_polynomial::fit: degree " + std::to_string(degree) +
                                    " is negative");
        if (values.size() != count)
            throw calibration_error("phase_polynomial::fit: " + std::to_string(count) +
                                    " phases and " + std::to_string(values.size()) +
                                    " values; expected equal counts");
        const std::size_t unknowns = static_cast<std::size_t>(degree) + 1;
        if (count < unknowns)
            throw calibration_error("phase_polynomial::fit: " + std::to_string(count) +
                                    " samples cannot determine a polynomial of degree " +
                                    std::to_string(degree));
        Eigen::MatrixXd A(static_cast<Eigen::Index>(count), static_cast<Eigen::Index>(unknowns));
        Eigen::VectorXd b(static_cast<Eigen::Index>(count));
        for (std::size_t j = 0; j < count; ++j) {
            if (!std::isfinite(phases[j]) || !std::isfinite(values[j]))
                throw calibration_error("phase_polynomial::fit: sample " + std::to_string(j) +
                                        " is not finite");
            const double x = phases[j] / pi - 1.0;
            const auto r = static_cast<Eigen::Index>(j);
            double p_prev = 1.0, p = x;
            A(r, 0) = 1.0;
            if (unknowns > 1) A(r, 1) = x;
            for (std::size_t n = 1; n + 1 < unknowns; ++n) {
                const double nd = static_cast<double>(n);
                const double p_next = ((2 * nd + 1) * x * p - nd * p_prev) / (nd + 1);
                p_prev = p;
                p = p_next;
                A(r, static_cast<Eigen::Index>(n + 1)) = p;
            }
            b[r] = values[j];
        }
        const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
        if (qr.rank() < static_cast<Eigen::Index>(unknowns))
            throw calibration_error("phase_polynomial::fit: the sampled phases do not determine a "
                                    "polynomial of degree " +
                                    std::to_string(degree) + "; sweep more distinct phases");
        const Eigen::VectorXd x = qr.solve(b);
        return phase_polynomial(std::vector<double>(x.data(), x.data() + x.size()));
    }

  private:
    std::vector<double> c_;
};

} // namespace dtof
