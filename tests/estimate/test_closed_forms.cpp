#include <doctest/doctest.h>

#include <cmath>
#include <dtof/core/core.hpp>
#include <dtof/estimate/estimate.hpp>
#include <dtof/model/model.hpp>

using namespace dtof;

namespace {
constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();
const auto model = sinusoidal_model(plan);

struct quad {
    double h0, h90, m0, m90;
};
// The four readings of one pixel, all exposures starting at t0 (simultaneous,
// e.g. a dual sensor), from the exact forward model.
quad readings(double distance, double velocity, double t0 = 0.0, double amplitude = 1.0) {
    const auto s = received_light::colocated(amplitude, 0.3, distance, velocity, t0);
    return {model.difference(model.window(plan.heterodyne_hz(), 0.0, t0), s),
            model.difference(model.window(plan.heterodyne_hz(), pi / 2, t0), s),
            model.difference(model.window(plan.illumination_hz(), 0.0, t0), s),
            model.difference(model.window(plan.illumination_hz(), pi / 2, t0), s)};
}
} // namespace

TEST_CASE("exact ratio inversion: 1e-6 relative from 0.1 to 300 m/s both ways") {
    double worst = 0.0;
    for (double speed = 0.1; speed <= 300.0; speed *= 1.25)
        for (double sign : {1.0, -1.0})
            for (double d : {0.3, 1.1, 2.6, 4.2}) {
                const double v = sign * speed;
                const quad q = readings(d, v, 6 * plan.exposure_s());
                const double est = velocity_of_ratio(plan, heterodyne_ratio(q.h0, q.m0));
                worst = std::max(worst, std::fabs(est - v) / std::fabs(v));
                // psi = pi/2 pair and the quadrature estimator as well
                const double est90 =
                    velocity_of_ratio(plan, heterodyne_ratio(q.h90, q.m90), ratio_phase::psi_90);
                worst = std::max(worst, std::fabs(est90 - v) / std::fabs(v));
                const double estq = quadrature_velocity(plan, q.h0, q.h90, q.m0, q.m90);
                worst = std::max(worst, std::fabs(estq - v) / std::fabs(v));
            }
    MESSAGE("worst relative velocity error, exact inversions: " << worst);
    CHECK(worst < 1e-6);
}

TEST_CASE("the linear formula is about 3 % off at 100 m/s, the exact one is not") {
    const quad q = readings(1.7, 100.0);
    const double r = heterodyne_ratio(q.h0, q.m0);
    CHECK(r == doctest::Approx(-0.0309).epsilon(0.01)); // model.md: r = -0.031 at 100 m/s
    const double lin = linear_velocity_of_ratio(plan, r);
    const double lin_error = (lin - 100.0) / 100.0; // the linear formula overestimates
    MESSAGE("linear formula error at 100 m/s: " << lin_error * 100 << " %");
    CHECK(lin_error > 0.029);
    CHECK(lin_error < 0.032);
    CHECK(paper::linear_velocity(plan, r) == doctest::Approx(lin));
    CHECK(velocity_of_ratio(plan, r) == doctest::Approx(100.0).epsilon(1e-7));
}

TEST_CASE("signs follow model.md: towards the camera is positive, r < 0 for l > k") {
    const quad towards = readings(2.0, 5.0), away = readings(2.0, -5.0);
    CHECK(heterodyne_ratio(towards.h0, towards.m0) < 0);
    CHECK(heterodyne_ratio(away.h0, away.m0) > 0);
    CHECK(velocity_of_ratio(plan, heterodyne_ratio(towards.h0, towards.m0)) > 0);
    // phase grows with distance
    const quad near = readings(1.0, 0.0), far = readings(1.2, 0.0);
    CHECK(homodyne_phase(far.m0, far.m90).phase_rad > homodyne_phase(near.m0, near.m90).phase_rad);
    // the paper's Eq. 8 as printed has the opposite sign and half the magnitude
    CHECK(paper::doppler_shift_eq8(5.0, plan.illumination_hz()) ==
          doctest::Approx(-0.5 * plan.doppler_shift(5.0)));
}

TEST_CASE(
    "noise-free depth within 1e-6 m over the unambiguous range, corrected to the reference time") {
    const double range = plan.unambiguous_range_m();
    const double T = plan.exposure_s();
    double worst = 0.0, worst_amp = 0.0;
    for (double v : {0.0, 20.0, -60.0}) {
        for (int i = 0; i < 400; ++i) {
            const double d_ref = range * (i + 0.5) / 400.0; // depth at t_ref = 0
            const double t0 = 4 * T; // exposures start later: the target has moved
            // received_light::colocated takes the distance at `at_s`: give it at t_ref = 0
            const auto s = received_light::colocated(0.9, 0.0, d_ref, v, 0.0);
            const double m0 = model.difference(model.window(plan.illumination_hz(), 0.0, t0), s);
            const double m90 =
                model.difference(model.window(plan.illumination_hz(), pi / 2, t0), s);
            const double h0 = model.difference(model.window(plan.heterodyne_hz(), 0.0, t0), s);
            const double h90 = model.difference(model.window(plan.heterodyne_hz(), pi / 2, t0), s);
            const auto ph = homodyne_phase(m0, m90);
            const double dw = plan.doppler_shift(quadrature_velocity(plan, h0, h90, m0, m90));
            const double d = corrected_depth(plan, ph.phase_rad, dw, t0 + T / 2, 0.0);
            double err = std::fabs(d - d_ref);
            err = std::min(err, range - err); // depth wraps at the range
            worst = std::max(worst, err);
            const double a = amplitude_of_magnitude(plan, ph.magnitude, dw);
            worst_amp = std::max(worst_amp, std::fabs(a - 0.9) / 0.9);
        }
    }
    MESSAGE("worst depth error: " << worst << " m, amplitude: " << worst_amp);
    CHECK(worst < 1e-6);
    CHECK(worst_amp < 1e-4); // the sum-frequency terms: ~1 / (2 pi k)
}

TEST_CASE("the paper's approximate model is close to the exact one, not equal") {
    const auto s = received_light::colocated(1.0, 0.0, 1.0, 50.0, 0.0);
    const double exact_m = model.difference(model.window(plan.illumination_hz(), 0.0, 0.0), s);
    const double phi_mid =
        phase_of_depth(plan, 1.0) - plan.doppler_shift(50.0) * plan.exposure_s() / 2;
    const double approx_m = paper::homodyne_eq9(1.0, plan.exposure_s(), 0.0, phi_mid, 0.0, 0.0);
    CHECK(approx_m == doctest::Approx(exact_m).epsilon(1e-3));
    const double exact_h = model.difference(model.window(plan.heterodyne_hz(), 0.0, 0.0), s);
    const double approx_h =
        paper::heterodyne_eq14(plan, 1.0, 0.0, phi_mid, plan.doppler_shift(50.0), 0.0);
    CHECK(approx_h == doctest::Approx(exact_h).epsilon(0.03)); // linear ratio: 1.5 % at 50 m/s
    CHECK(std::fabs(approx_h - exact_h) > 1e-3 * std::fabs(exact_h));
}
