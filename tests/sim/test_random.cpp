// The noise generator: reproducible per seed, and the right distributions
// (checked against the exact Poisson probabilities and normal moments).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "dtof/sim/random.hpp"

using dtof::sim::random_source;

TEST_CASE("the same seed gives the same variates, another seed others") {
    random_source a(42), b(42), c(43);
    int differ = 0;
    for (int i = 0; i < 1000; ++i) {
        const double ua = a.uniform(), ub = b.uniform(), uc = c.uniform();
        CHECK(ua == ub);
        differ += ua != uc;
        CHECK(a.poisson(1e4) == b.poisson(1e4));
        CHECK(a.normal() == b.normal());
        (void)c.poisson(1e4);
        (void)c.normal();
    }
    CHECK(differ > 990);
}

TEST_CASE("uniform variates lie strictly inside (0, 1) with mean 1/2") {
    random_source r(7);
    double sum = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        const double u = r.uniform();
        REQUIRE(u > 0.0);
        REQUIRE(u < 1.0);
        sum += u;
    }
    CHECK(sum / n == doctest::Approx(0.5).epsilon(0.005));
}

TEST_CASE("normal variates have mean 0, variance 1 and 68.27 % within one sigma") {
    random_source r(11);
    const int n = 200000;
    double s1 = 0, s2 = 0;
    int inside = 0;
    for (int i = 0; i < n; ++i) {
        const double z = r.normal();
        s1 += z;
        s2 += z * z;
        inside += std::fabs(z) < 1.0;
    }
    const double mean = s1 / n, var = s2 / n - mean * mean;
    CHECK(std::fabs(mean) < 5.0 / std::sqrt(n));
    CHECK(std::fabs(var - 1.0) < 5.0 * std::sqrt(2.0 / n));
    // erf(1/sqrt 2) = 0.682689...
    CHECK(std::fabs(static_cast<double>(inside) / n - 0.682689) < 5.0 * std::sqrt(0.68 * 0.32 / n));
}

namespace {
/// Pearson chi-square of Poisson(mean) samples against the exact pmf
/// e^-mean mean^k / k!, over bins with at least 20 expected counts (tails pooled).
double poisson_chi_square(double mean, int n, std::uint64_t seed, int& dof) {
    random_source r(seed);
    const int kmax = static_cast<int>(mean + 12.0 * std::sqrt(mean) + 20.0);
    std::vector<double> counts(static_cast<std::size_t>(kmax) + 1, 0.0);
    for (int i = 0; i < n; ++i) {
        const auto k = r.poisson(mean);
        REQUIRE(k >= 0);
        counts[static_cast<std::size_t>(std::min<std::int64_t>(k, kmax))] += 1.0;
    }
    std::vector<double> pmf(counts.size());
    for (int k = 0; k <= kmax; ++k)
        pmf[static_cast<std::size_t>(k)] =
            std::exp(-mean + k * std::log(mean) - std::lgamma(k + 1.0));
    double chi2 = 0, obs = 0, expct = 0;
    dof = -1;
    for (std::size_t k = 0; k < counts.size(); ++k) {
        obs += counts[k];
        expct += pmf[k] * n;
        if (expct >= 20.0 || k + 1 == counts.size()) {
            chi2 += (obs - expct) * (obs - expct) / std::max(expct, 1e-9);
            ++dof;
            obs = expct = 0;
        }
    }
    return chi2;
}
} // namespace

TEST_CASE("Poisson variates follow the exact distribution on both sides of the algorithm switch") {
    for (double mean : {0.3, 2.5, 9.99, 10.0, 37.0, 400.0}) {
        CAPTURE(mean);
        int dof = 0;
        const double chi2 = poisson_chi_square(mean, 100000, 1234, dof);
        REQUIRE(dof >= 2);
        // chi-square with dof degrees of freedom: mean dof, sd sqrt(2 dof); 5 sd is a generous
        // bound
        CHECK(chi2 < dof + 5.0 * std::sqrt(2.0 * dof));
    }
}

TEST_CASE("Poisson variates of sensor-sized means have the right mean and variance") {
    for (double mean : {5e3, 1e5}) {
        CAPTURE(mean);
        random_source r(99);
        const int n = 50000;
        double s1 = 0, s2 = 0;
        for (int i = 0; i < n; ++i) {
            const double k = static_cast<double>(r.poisson(mean));
            s1 += k;
            s2 += k * k;
        }
        const double m = s1 / n, v = s2 / n - m * m;
        CHECK(std::fabs(m - mean) < 5.0 * std::sqrt(mean / n));
        CHECK(std::fabs(v / mean - 1.0) < 5.0 * std::sqrt(2.0 / n));
    }
    random_source r(1);
    CHECK(r.poisson(0.0) == 0);
    CHECK(r.poisson(-3.0) == 0);
}
