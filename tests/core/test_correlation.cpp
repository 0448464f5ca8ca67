#include <doctest/doctest.h>

#include <cmath>
#include <dtof/core/correlation.hpp>
#include <dtof/core/plan.hpp>

#include "brute_force.hpp"

using namespace dtof;
using dtof_test::bf_problem;

namespace {

constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();

// 62 500 panels x 16 = 1e6 samples.
constexpr std::size_t panels = 62'500;

struct case_t {
    double f_sensor, psi, t0, distance, velocity;
};

template <class S, class G>
void check_against_brute_force(const S& sensor, const G& illum, const case_t& c, double ambient,
                               std::size_t n_panels = panels) {
    const double T = plan.exposure_s();
    const auto s = received_light::colocated(0.8, ambient, c.distance, c.velocity, c.t0);
    const exposure_window w{c.f_sensor, c.psi, c.t0, T};
    const double closed = correlate(sensor, illum, plan.illumination_hz(), w, s);

    bf_problem p{c.f_sensor, c.psi, plan.illumination_hz(), c.t0, T};
    p.sensor.clear();
    p.illum.clear();
    for (std::size_t m = 1; m <= sensor.harmonic_count(); ++m) p.sensor.push_back({sensor.amplitude(m), sensor.phase(m)});
    for (std::size_t n = 1; n <= illum.harmonic_count(); ++n) p.illum.push_back({illum.amplitude(n), illum.phase(n)});
    p.illum_dc = illum.dc();
    p.a = 0.8L;
    p.b = ambient;
    p.L0 = 2.0L * c.distance;
    p.Ldot = -2.0L * c.velocity;
    const double reference = static_cast<double>(dtof_test::brute_force(p, n_panels));
    const double scale = 0.5 * 0.8 * T; // a T / 2: the homodyne signal at full contrast
    INFO("f_sensor=" << c.f_sensor << " psi=" << c.psi << " t0=" << c.t0 << " d=" << c.distance
                     << " v=" << c.velocity << " closed=" << closed << " brute=" << reference);
    if (std::fabs(reference) > 1e-4 * scale)
        CHECK(std::fabs(closed - reference) <= 1e-7 * std::fabs(reference));
    else
        CHECK(std::fabs(closed - reference) <= 1e-11 * scale);
}

} // namespace

TEST_CASE("closed-form correlation matches brute-force integration: sinusoids") {
    const double fg = plan.illumination_hz(), fh = plan.heterodyne_hz();
    const double T = plan.exposure_s();
    for (double f : {fg, fh})
        for (double v : {0.0, 0.1, -30.0, 300.0})
            for (double t0 : {7.0 * T, 0.3e-3 + 2.0 * T /* not a multiple of T */})
                check_against_brute_force(sinusoid{}, sinusoid{1.0}, {f, 0.7, t0, 1.37, v}, 0.5);
}

TEST_CASE("closed-form correlation matches brute-force integration: harmonic signals") {
    const double fg = plan.illumination_hz(), fh = plan.heterodyne_hz();
    const double T = plan.exposure_s();
    harmonic_signal<3> sensor{{{{1.0, 0.0}, {0.05, 0.4}, {0.2, 2.0}}}};
    auto illum = square_wave<3>(1.2);
    illum.coefficients[1] = {0.08, -1.0}; // a small even harmonic too
    for (double f : {fg, fh})
        for (double v : {0.0, -100.0, 300.0})
            for (double t0 : {0.0, 0.4e-3 + 3.0 * T})
                // 2.5e6 samples: the fastest product term here is at 6 f_g
                check_against_brute_force(sensor, illum, {f, 1.9, t0, 3.1, v}, 2.0, 5 * panels / 2);
}

TEST_CASE("sinc is accurate near zero and matches sin(x)/x elsewhere") {
    CHECK(sinc(0.0) == 1.0);
    CHECK(sinc(1e-5) == doctest::Approx(1.0 - 1e-10 / 6.0).epsilon(1e-15));
    CHECK(sinc(2.0) == doctest::Approx(std::sin(2.0) / 2.0).epsilon(1e-15));
}
