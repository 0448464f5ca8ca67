#include <doctest/doctest.h>

#include <cmath>
#include <dtof/core/orthogonality.hpp>
#include <dtof/core/plan.hpp>
#include <dtof/core/signal.hpp>
#include <vector>

using namespace dtof;

TEST_CASE("square and triangle presets match the Fourier series of the sampled waveforms") {
    // An ideal square wave sign(cos x) has harmonics (4/pi) (-1)^((n-1)/2) / n;
    // a triangle 1 - 2|x|/pi on [-pi, pi] has (8/pi^2) / n^2, odd n.
    constexpr int M = 4096;
    std::vector<double> sq(M), tri(M);
    for (int j = 0; j < M; ++j) {
        const double x = 2 * M_PI * (j + 0.5) / M; // offset samples avoid the jumps
        sq[j] = std::cos(x) >= 0 ? 1.0 : -1.0;
        const double xr = std::remainder(x, 2 * M_PI);
        tri[j] = 1.0 - 2.0 * std::fabs(xr) / M_PI;
    }
    const auto s = harmonics_from_period(sq, 7);
    const auto t = harmonics_from_period(tri, 7);
    constexpr auto sw = square_wave<7>();
    constexpr auto tw = triangle_wave<7>();
    for (std::size_t n = 1; n <= 7; ++n) {
        // normalise to the fundamental, as the presets are
        CHECK(s.amplitude(n) / s.amplitude(1) == doctest::Approx(sw.amplitude(n)).epsilon(2e-3));
        CHECK(t.amplitude(n) / t.amplitude(1) == doctest::Approx(tw.amplitude(n)).epsilon(2e-3));
        if (n % 2 == 1) { // same sign: compare the signed cosine coefficients
            CHECK(std::cos(s.phase(n) - s.phase(1)) * std::cos(sw.phase(n)) > 0);
        }
    }
    CHECK(s.amplitude(1) == doctest::Approx(4 / M_PI).epsilon(1e-5));
    CHECK(t.amplitude(1) == doctest::Approx(8 / (M_PI * M_PI)).epsilon(1e-5));
}

TEST_CASE("harmonics from samples recover a known series and reject too few samples") {
    harmonic_signal<3> g{{{{1.0, 0.3}, {0.2, -1.1}, {0.05, 2.0}}}, 0.7};
    std::vector<double> samples(64);
    for (std::size_t j = 0; j < samples.size(); ++j) samples[j] = evaluate(g, 2 * M_PI * j / 64.0);
    const auto h = harmonics_from_period(samples, 3);
    CHECK(h.dc() == doctest::Approx(0.7).epsilon(1e-13));
    for (std::size_t n = 1; n <= 3; ++n) {
        CHECK(h.amplitude(n) == doctest::Approx(g.amplitude(n)).epsilon(1e-12));
        CHECK(std::remainder(h.phase(n) - g.phase(n), 2 * M_PI) == doctest::Approx(0.0).epsilon(1e-12));
    }
    CHECK_THROWS_WITH_AS(harmonics_from_period(std::vector<double>(6, 0.0), 3),
                         doctest::Contains("need more than 6"), domain_error);
}

TEST_CASE("constexpr orthogonality of plans and signal models") {
    constexpr auto p = design<mhz(30), ms(1.5)>();
    static_assert(check_orthogonality(p, sinusoid{}, sinusoid{1.0}).orthogonal);
    static_assert(check_orthogonality(p, square_wave<15>(), square_wave<15>()).orthogonal);
    // l = 2k would put the sensor fundamental on the illumination's 2nd harmonic
    constexpr frequency_plan bad{3, 6, 1'000'000};
    constexpr auto r = check_orthogonality(bad, sinusoid{}, harmonic_signal<2>{{{{1.0, 0.0}, {0.1, 0.0}}}});
    static_assert(!r.orthogonal && r.sensor_harmonic == 1 && r.illumination_harmonic == 2);
    CHECK(r.illumination_harmonic == 2);
}
