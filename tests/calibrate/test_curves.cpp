#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include <dtof/calibrate/fourier.hpp>
#include <dtof/calibrate/periodic_table.hpp>
#include <dtof/calibrate/polynomial.hpp>

using namespace dtof;

TEST_CASE("wrap_signed maps differences into [-pi, pi)") {
    CHECK(wrap_signed(0.0) == 0.0);
    CHECK(wrap_signed(two_pi + 0.25) == doctest::Approx(0.25));
    CHECK(wrap_signed(-two_pi - 0.25) == doctest::Approx(-0.25));
    CHECK(wrap_signed(pi + 0.1) == doctest::Approx(-pi + 0.1));
    CHECK(wrap_signed(3.0 * two_pi - 0.1) == doctest::Approx(-0.1));
}

TEST_CASE("a Fourier fit recovers a hand-written trigonometric polynomial") {
    // f = 0.3 + 0.5 cos phi - 0.2 sin phi + 0.07 cos 4 phi + 0.01 sin 7 phi, sampled at
    // 40 irregular phases covering the circle
    auto f = [](double p) {
        return 0.3 + 0.5 * std::cos(p) - 0.2 * std::sin(p) + 0.07 * std::cos(4 * p) +
               0.01 * std::sin(7 * p);
    };
    std::vector<double> phases, values;
    for (int i = 0; i < 40; ++i) {
        const double p =
            two_pi * (i + 0.3 * std::sin(1.7 * i)) / 40.0 - 1.0; // some negative: wrapped
        phases.push_back(p);
        values.push_back(f(p));
    }
    const auto s = fourier_series::fit(phases, values, 8);
    CHECK(s.order() == 8);
    CHECK(s.mean() == doctest::Approx(0.3).epsilon(1e-12));
    CHECK(s.cosine()[0] == doctest::Approx(0.5).epsilon(1e-12));
    CHECK(s.sine()[0] == doctest::Approx(-0.2).epsilon(1e-12));
    CHECK(s.cosine()[3] == doctest::Approx(0.07).epsilon(1e-11));
    CHECK(s.sine()[6] == doctest::Approx(0.01).epsilon(1e-10));
    CHECK(std::fabs(s.cosine()[5]) < 1e-12);
    // the slope against the hand-written derivative
    const double p = 1.234;
    const double df =
        -0.5 * std::sin(p) - 0.2 * std::cos(p) - 0.28 * std::sin(4 * p) + 0.07 * std::cos(7 * p);
    CHECK(s.slope(p) == doctest::Approx(df).epsilon(1e-11));
    CHECK(s.value(p + 3 * two_pi) == doctest::Approx(f(p)).epsilon(1e-11));
}

TEST_CASE("a Fourier fit refuses sweeps that do not determine it") {
    std::vector<double> phases, values;
    for (int i = 0; i < 30; ++i) {
        phases.push_back(0.1 * i); // covers 2.9 rad of the circle only
        values.push_back(1.0);
    }
    CHECK_THROWS_AS(fourier_series::fit(phases, values, 4), calibration_error);
    CHECK_NOTHROW(fourier_series::fit(phases, values, 0)); // a constant needs no coverage
    const std::vector<double> few{0.0, 1.0, 2.0};
    CHECK_THROWS_AS(fourier_series::fit(few, few, 2), calibration_error);
    const std::vector<double> two{0.0, 1.0};
    CHECK_THROWS_AS(fourier_series::fit(few, two, 1), calibration_error);
    std::vector<double> bad = {0.0, 2.0, 4.0, 6.0, NAN};
    CHECK_THROWS_AS(fourier_series::fit(bad, bad, 1), calibration_error);
    try {
        fourier_series::fit(phases, values, 4);
    } catch (const calibration_error& e) {
        CHECK(std::string(e.what()).find("gap") != std::string::npos);
    }
}

TEST_CASE("the periodic table interpolates within the cubic Hermite bound") {
    // a single harmonic n of amplitude A: the bound is A (n h)^4 / 384, plus float storage
    for (int n : {1, 4, 8}) {
        std::vector<double> cosine(static_cast<std::size_t>(n), 0.0),
            sine(static_cast<std::size_t>(n), 0.0);
        cosine[static_cast<std::size_t>(n - 1)] = 0.07;
        sine[static_cast<std::size_t>(n - 1)] = -0.02;
        const fourier_series s(0.01, cosine, sine);
        for (int nodes : {64, 256}) {
            const periodic_table t(s, nodes);
            const double h = two_pi / nodes;
            const double bound = std::hypot(0.07, 0.02) * std::pow(n * h, 4) / 384.0 + 1e-8;
            double worst = 0.0;
            for (int i = 0; i < 5000; ++i) {
                const double p = -7.0 + 14.0 * i / 4999.0; // across several turns
                worst = std::max(worst, std::fabs(t(p) - s.value(p)));
            }
            INFO("harmonic " << n << ", " << nodes << " nodes: worst " << worst << ", bound "
                             << bound);
            CHECK(worst <= bound);
            CHECK(t(two_pi) == doctest::Approx(t(0.0)).epsilon(1e-7)); // periodic
        }
    }
    const periodic_table empty;
    CHECK(std::isnan(empty(1.0)));
    CHECK_THROWS_AS(periodic_table(fourier_series(0.0, {}, {}), 3), calibration_error);
}

TEST_CASE("a polynomial fit recovers a hand-written polynomial in phase") {
    // p(phi) = 1 - 0.5 phi + 0.25 phi^2 - 0.01 phi^5
    auto p = [](double x) { return 1.0 - 0.5 * x + 0.25 * x * x - 0.01 * std::pow(x, 5); };
    std::vector<double> phases, values;
    for (int i = 0; i < 50; ++i) {
        const double x = two_pi * (i + 0.5) / 50.0;
        phases.push_back(x);
        values.push_back(p(x));
    }
    const auto fit5 = phase_polynomial::fit(phases, values, 5);
    CHECK(fit5.degree() == 5);
    for (double x : {0.0, 0.7, 3.3, 6.2})
        CHECK(fit5(x) == doctest::Approx(p(x)).epsilon(1e-11));
    // degree 4 cannot represent it: a residual remains
    const auto fit4 = phase_polynomial::fit(phases, values, 4);
    CHECK(std::fabs(fit4(0.0) - p(0.0)) > 1e-3);
    // high degrees stay well conditioned in the Legendre basis
    const auto fit15 = phase_polynomial::fit(phases, values, 15);
    CHECK(fit15(4.0) == doctest::Approx(p(4.0)).epsilon(1e-9));
    CHECK_THROWS_AS(
        phase_polynomial::fit(std::vector<double>{1.0, 2.0}, std::vector<double>{1.0, 2.0}, 2),
        calibration_error);
}
