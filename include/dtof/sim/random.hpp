#pragma once
// Deterministic random numbers for the sensor noise. The generator is
// std::mt19937_64, whose output sequence the C++ standard fixes; the uniform,
// normal and Poisson variates are coded here rather than taken from
// <random>'s distributions, whose algorithms differ between standard
// libraries (libstdc++, libc++, MSVC). A seed therefore gives the same noise
// with any standard library, up to the last-bit behaviour of the C library's
// exp, log, sqrt, cos and lgamma.
#include <cmath>
#include <cstdint>
#include <random>

#include "../core/constants.hpp"

namespace dtof::sim {

class random_source {
  public:
    explicit random_source(std::uint64_t seed = 1) : engine_(seed) {}

    /// Uniform in (0, 1): 53 random bits, never exactly 0 or 1.
    double uniform() {
        const std::uint64_t bits = engine_() >> 11; // 53 bits
        return (static_cast<double>(bits) + 0.5) * 0x1.0p-53;
    }

    /// Standard normal (Box-Muller; the second value of each pair is kept).
    double normal() {
        if (has_spare_) {
            has_spare_ = false;
            return spare_;
        }
        const double r = std::sqrt(-2.0 * std::log(uniform()));
        const double angle = two_pi * uniform();
        spare_ = r * std::sin(angle);
        has_spare_ = true;
        return r * std::cos(angle);
    }

    /// Poisson variate of mean `mean` >= 0. Exact for every mean: inversion by
    /// sequential search below 10, Hormann's transformed rejection (PTRS,
    /// "The transformed rejection method for generating Poisson random
    /// variables", 1993) above.
    std::int64_t poisson(double mean) {
        if (!(mean > 0.0)) return 0;
        if (mean < 10.0) return poisson_inversion(mean);
        return poisson_ptrs(mean);
    }

  private:
    std::int64_t poisson_inversion(double mean) {
        // Multiply uniforms until the product falls below exp(-mean).
        const double limit = std::exp(-mean);
        double product = uniform();
        std::int64_t k = 0;
        while (product > limit) {
            product *= uniform();
            ++k;
        }
        return k;
    }

    std::int64_t poisson_ptrs(double mean) {
        const double slam = std::sqrt(mean);
        const double loglam = std::log(mean);
        const double b = 0.931 + 2.53 * slam;
        const double a = -0.059 + 0.02483 * b;
        const double invalpha = 1.1239 + 1.1328 / (b - 3.4);
        const double vr = 0.9277 - 3.6224 / (b - 2.0);
        for (;;) {
            const double u = uniform() - 0.5;
            const double v = uniform();
            const double us = 0.5 - std::fabs(u);
            const double kf = std::floor((2.0 * a / us + b) * u + mean + 0.43);
            if (us >= 0.07 && v <= vr) return static_cast<std::int64_t>(kf);
            if (kf < 0.0 || (us < 0.013 && v > us)) continue;
            if (std::log(v) + std::log(invalpha) - std::log(a / (us * us) + b) <=
                -mean + kf * loglam - std::lgamma(kf + 1.0))
                return static_cast<std::int64_t>(kf);
        }
    }

    std::mt19937_64 engine_;
    double spare_ = 0.0;
    bool has_spare_ = false;
};

} // namespace dtof::sim
