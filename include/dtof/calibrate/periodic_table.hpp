#pragma once
// A lookup table of a periodic function of phase: values and slopes at N
// uniform nodes phi_i = 2 pi i / N, interpolated by cubic Hermite segments,
// periodic across 0 = 2 pi. With exact slopes the interpolation error is
// at most h^4 |f''''| / 384 (h = 2 pi / N): a harmonic n of amplitude A is
// reproduced to A (n h)^4 / 384, 4e-6 A for n = 8 and N = 256, 2.4e-7 A for
// n = 4. Values are stored in float:
// the tables hold small corrections (offsets of ~1e-4, phase errors of
// ~0.1 rad), so float's 6e-8 relative precision is far below their noise.
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "fourier.hpp"

namespace dtof {

class periodic_table {
  public:
    /// An empty table: evaluates to NaN (an uncalibrated pixel).
    periodic_table() = default;

    /// The table of a Fourier series at `nodes` uniform phases.
    periodic_table(const fourier_series& f, int nodes) {
        if (nodes < 4)
            throw calibration_error("periodic_table: " + std::to_string(nodes) +
                                    " nodes; expected at least 4");
        const std::size_t n = static_cast<std::size_t>(nodes);
        values_.resize(n);
        slopes_.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            const double phi = two_pi * static_cast<double>(i) / static_cast<double>(n);
            values_[i] = static_cast<float>(f.value(phi));
            slopes_[i] = static_cast<float>(f.slope(phi));
        }
    }

    bool empty() const { return values_.empty(); }
    int size() const { return static_cast<int>(values_.size()); }
    const std::vector<float>& values() const { return values_; }
    const std::vector<float>& slopes() const { return slopes_; }

    /// f(phi) for any phi (wrapped); NaN for an empty table or a non-finite phi.
    double operator()(double phi) const {
        if (values_.empty() || !std::isfinite(phi)) return std::numeric_limits<double>::quiet_NaN();
        const double n = static_cast<double>(values_.size());
        const double h = two_pi / n;
        const double u = wrap_phase(phi) / h; // in [0, n)
        std::size_t i = static_cast<std::size_t>(u);
        if (i >= values_.size()) i = values_.size() - 1;
        const std::size_t j = i + 1 == values_.size() ? 0 : i + 1;
        const double t = u - static_cast<double>(i);
        const double t2 = t * t, t3 = t2 * t;
        const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t;
        const double h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
        return h00 * values_[i] + h10 * h * slopes_[i] + h01 * values_[j] + h11 * h * slopes_[j];
    }

  private:
    std::vector<float> values_, slopes_;
};

} // namespace dtof
