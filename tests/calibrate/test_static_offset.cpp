#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <dtof/calibrate/static_offset.hpp>
#include <dtof/core/orthogonality.hpp>
#include <dtof/estimate/quadrature.hpp>
#include <dtof/estimate/ratio.hpp>

#include "rig.hpp"

using namespace dtof;

namespace {

constexpr double eps = 2e-4; // exposure T (1 + eps)

// A static sweep at one pixel: the generator's illumination phase stepped over
// one turn, target at `distance`; readings for the two heterodyne subframes.
template <class Camera>
void sweep(const Camera& cam, double distance, int steps, std::vector<static_reading>& h0,
           std::vector<static_reading>& h90) {
    for (int j = 0; j < steps; ++j) {
        const auto r = cam.read(cam.swept_target(distance, two_pi * j / steps));
        h0.push_back({r.h0, r.m0, r.m90});
        h90.push_back({r.h90, r.m0, r.m90});
    }
}

struct worst {
    double before = 0, after = 0, excess = 0; // excess: after / predicted residual
};

// Moving targets at 12 depths over the 5 m range and 7 speeds. Before: the
// plain estimators. After: the heterodyne readings corrected by the curves.
//
// What remains after calibration is predicted: the exposure's excess eps T
// integrates at the end of the exposure, where a moving target's phase has
// drifted by y = dw T / 2 from the midpoint phase the table is indexed by. The
// ratio h0 / m0 then keeps eps [cos(X - y) / cos X - 1] ~ eps y tan X; the
// quadrature ratio about eps y (harmonic n drifts by n y, weighted by its
// share of the signal). In m/s divide by |dr/dv|.
template <class Camera>
void velocity_bias(const Camera& cam, const static_offset_curve& c0, const static_offset_curve& c90,
                   worst& ratio, worst& quadrature, double ambient = 0.5) {
    const double per_mps = std::fabs(cam.plan.ratio_per_mps());
    for (int i = 0; i < 12; ++i) {
        const double d = 0.21 + 0.4 * i;
        for (double v : {-30.0, -10.0, -3.0, 0.0, 3.0, 10.0, 30.0}) {
            const auto r = cam.read(received_light::colocated(0.8, ambient, d, v));
            const double phi = std::atan2(-r.m90, r.m0);
            const double y = std::fabs(cam.plan.doppler_shift(v)) * cam.plan.exposure_s() / 2;
            // h0 / m0 is usable only away from the zero crossings of m0 (there its
            // noise explodes on any real pixel; the quadrature plan has no such limit)
            if (std::fabs(std::cos(phi)) > 0.3) {
                const double before = velocity_of_ratio(cam.plan, r.h0 / r.m0) - v;
                const double after =
                    velocity_of_ratio(cam.plan, c0.correct_ratio(r.h0 / r.m0, r.m0, r.m90)) - v;
                const double predicted =
                    eps * y * (std::fabs(std::tan(phi)) + 1.0) / per_mps + 1e-3;
                ratio.before = std::max(ratio.before, std::fabs(before));
                ratio.after = std::max(ratio.after, std::fabs(after));
                ratio.excess = std::max(ratio.excess, std::fabs(after) / predicted);
            }
            const double before = quadrature_velocity(cam.plan, r.h0, r.h90, r.m0, r.m90) - v;
            const double after =
                quadrature_velocity(cam.plan, c0.correct_heterodyne(r.h0, r.m0, r.m90),
                                    c90.correct_heterodyne(r.h90, r.m0, r.m90), r.m0, r.m90) -
                v;
            const double predicted = eps * y / per_mps + 1e-3;
            quadrature.before = std::max(quadrature.before, std::fabs(before));
            quadrature.after = std::max(quadrature.after, std::fabs(after));
            quadrature.excess = std::max(quadrature.excess, std::fabs(after) / predicted);
        }
    }
}

template <class Camera>
void check_exposure_calibration(const std::string& name, const Camera& cam) {
    std::vector<static_reading> s0, s90;
    sweep(cam, 1.0, 64, s0, s90);
    const auto c0 = static_offset_curve::fit(s0), c90 = static_offset_curve::fit(s90);
    worst ratio, quadrature;
    velocity_bias(cam, c0, c90, ratio, quadrature);
    MESSAGE(name << ": worst velocity bias, ratio h0/m0 " << ratio.before << " -> " << ratio.after
                 << " m/s; quadrature " << quadrature.before << " -> " << quadrature.after
                 << " m/s (residual / predicted: " << ratio.excess << ", " << quadrature.excess
                 << ")");
    // eps / |dr/dv| = 0.67 m/s before, at every depth and speed
    CHECK(ratio.before > 0.6);
    CHECK(quadrature.before > 0.6);
    // after: within 1.5x the drift residual predicted above (+ 1 mm/s)
    CHECK(ratio.excess < 1.5);
    CHECK(quadrature.excess < 1.5);
    CHECK(ratio.after < 0.1);
    CHECK(quadrature.after < 0.03);
    CHECK(quadrature.before / quadrature.after > 30);
    // The table scales the leak with the modulated light |M|. A leak of the
    // unmodulated light (ambient, DC) through a reference that is not
    // zero-mean over T (1 + eps) scales with the total light instead; it is
    // ~1 / (pi l) smaller here, so 6x the calibration's ambient changes little.
    worst ratio6, quadrature6;
    velocity_bias(cam, c0, c90, ratio6, quadrature6, 3.0);
    MESSAGE(name << ", ambient 6x the calibration's: ratio " << ratio6.after << " m/s, quadrature "
                 << quadrature6.after << " m/s");
    CHECK(ratio6.excess < 1.5);
    CHECK(quadrature6.excess < 1.5);
}

} // namespace

TEST_CASE("static offset of an exposure T (1 + 2e-4), sinusoidal signals") {
    const auto plan = make_plan(30e6, 1.5e-3);
    check_exposure_calibration("sinusoids", rig::camera(plan, sinusoid{}, sinusoid{1.0}, eps));
}

TEST_CASE("static offset of an exposure T (1 + 2e-4), square-wave sensor and illumination") {
    const auto plan = make_plan(30e6, 1.5e-3);
    check_exposure_calibration("square 7 / square 5",
                               rig::camera(plan, square_wave<7>(), square_wave<5>(1.0), eps));
}

TEST_CASE("static ratio offset: the table's r0 is what a static target reads") {
    // r0(phi) = o(phi) / cos(phi) for h0 / m0 and -o / sin(phi) for h90 / m90,
    // against the forward model's static readings at depths the sweep missed.
    const auto plan = make_plan(30e6, 1.5e-3);
    const auto cam = rig::camera(plan, square_wave<7>(), square_wave<5>(1.0), eps);
    std::vector<static_reading> s0, s90;
    sweep(cam, 2.0, 48, s0, s90);
    const auto c0 = static_offset_curve::fit(s0), c90 = static_offset_curve::fit(s90);
    for (double d : {0.13, 1.77, 3.01, 4.44}) {
        const auto r = cam.read(received_light::colocated(0.3, 2.0, d, 0.0));
        const double phi = std::atan2(-r.m90, r.m0);
        CHECK(c0.ratio_offset(phi, ratio_phase::psi_0) ==
              doctest::Approx(r.h0 / r.m0).epsilon(2e-3));
        CHECK(c90.ratio_offset(phi, ratio_phase::psi_90) ==
              doctest::Approx(r.h90 / r.m90).epsilon(2e-3));
        CHECK(std::fabs(c0.correct_ratio(r.h0 / r.m0, r.m0, r.m90)) < 1e-7);
        CHECK(std::fabs(c90.correct_ratio(r.h90 / r.m90, r.m0, r.m90, ratio_phase::psi_90)) < 1e-7);
    }
    // uncalibrated curves say so
    const static_offset_curve none;
    CHECK(std::isnan(none.correct_heterodyne(1.0, 1.0, 0.0)));
}

TEST_CASE("harmonic offsets of a plan with m l = n k: depth-dependent, removed by the table") {
    // k = 3, l = 5 (30 MHz, T = 100 ns): sensor harmonic 3 meets illumination
    // harmonic 5 at 15 / T, so a static scene does not read zero even with an
    // exact exposure, and the leak varies with depth (the paper's Fig. 5).
    const auto plan = make_plan(30e6, 100e-9, 2);
    REQUIRE(plan.k == 3);
    REQUIRE(plan.l == 5);
    const auto cam = rig::camera(plan, square_wave<7>(), square_wave<7>(1.0), 0.0);
    CHECK_FALSE(check_orthogonality(plan, cam.model.sensor, cam.model.illumination).orthogonal);
    // the leak, seen through the strongly wiggled phase of square x square
    // signals, is rich in harmonics of phi: 128 steps, order 24
    std::vector<static_reading> s0, s90;
    sweep(cam, 0.5, 128, s0, s90);
    static_offset_options options;
    options.order = 24;
    const auto c0 = static_offset_curve::fit(s0, options);
    double lo = 1e9, hi = -1e9, before = 0, after = 0;
    for (int i = 0; i < 500; ++i) {
        const double d = plan.unambiguous_range_m() * (i + 0.37) / 500.0;
        const auto r = cam.read(received_light::colocated(1.0, 0.5, d, 0.0));
        const double magnitude = std::hypot(r.m0, r.m90);
        lo = std::min(lo, r.h0 / magnitude);
        hi = std::max(hi, r.h0 / magnitude);
        before = std::max(before, std::fabs(r.h0) / magnitude);
        after = std::max(after, std::fabs(c0.correct_heterodyne(r.h0, r.m0, r.m90)) / magnitude);
    }
    MESSAGE("m l = n k plan: static h0 / |M| spans [" << lo << ", " << hi << "] over depth; worst "
                                                      << before << " -> " << after
                                                      << " after calibration");
    CHECK(hi - lo > 0.05); // strongly depth-dependent
    CHECK(before > 0.03);
    CHECK(after < 5e-4);
}

TEST_CASE("static offsets over a sensor from a noisy sweep: shared and per-pixel curves") {
    // 16 x 12 pixels viewing a tilted plane (every pixel at its own phase), with
    // vignetting; 64 generator phase steps; read noise of 2e-4 of the homodyne
    // magnitude per reading (a sweep averaged over many frames per step).
    const auto plan = make_plan(30e6, 1.5e-3);
    const auto cam = rig::camera(plan, square_wave<7>(), square_wave<5>(1.0), eps);
    const int W = 16, H = 12, steps = 64;
    auto depth = [](int x, int y) { return 1.0 + 0.011 * x + 0.017 * y; };
    auto amplitude = [](int x, int y) { return 1.0 - 0.02 * std::hypot(x - 7.5, y - 5.5); };
    const double sigma = 2e-4 * cam.read(received_light::colocated(1.0, 0.5, 1.0, 0.0)).m0 /
                         std::cos(phase_of_depth(plan, 1.0)); // 2e-4 of |M| at full amplitude
    rig::gaussian g(5);
    std::vector<image_buffer<float>> h0(steps, {W, H}), h90(steps, {W, H}), m0(steps, {W, H}),
        m90(steps, {W, H});
    for (int j = 0; j < steps; ++j)
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const auto r = rig::noisy(
                    cam.read(cam.swept_target(depth(x, y), two_pi * j / steps, amplitude(x, y))),
                    sigma, g);
                h0[j](x, y) = static_cast<float>(r.h0);
                h90[j](x, y) = static_cast<float>(r.h90);
                m0[j](x, y) = static_cast<float>(r.m0);
                m90[j](x, y) = static_cast<float>(r.m90);
            }
    std::vector<static_sweep_frame> f0, f90;
    for (int j = 0; j < steps; ++j) {
        f0.push_back({h0[j].view(), m0[j].view(), m90[j].view()});
        f90.push_back({h90[j].view(), m0[j].view(), m90[j].view()});
    }
    for (auto scope : {calibration_scope::shared, calibration_scope::per_pixel}) {
        const auto map0 = fit_static_offsets(f0, scope), map90 = fit_static_offsets(f90, scope);
        CHECK(map0.uncalibrated_pixels() == 0);
        double before = 0, after = 0, after_ms = 0;
        int n = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                // a target moving at 3 m/s, 0.37 m behind the calibration plane
                const auto r = cam.read(
                    received_light::colocated(amplitude(x, y), 0.5, depth(x, y) + 0.37, 3.0));
                const double vb = quadrature_velocity(plan, r.h0, r.h90, r.m0, r.m90) - 3.0;
                const double va =
                    quadrature_velocity(plan, map0.at(x, y).correct_heterodyne(r.h0, r.m0, r.m90),
                                        map90.at(x, y).correct_heterodyne(r.h90, r.m0, r.m90), r.m0,
                                        r.m90) -
                    3.0;
                before = std::max(before, std::fabs(vb));
                after = std::max(after, std::fabs(va));
                after_ms += va * va;
                ++n;
            }
        after_ms = std::sqrt(after_ms / n);
        const bool shared = scope == calibration_scope::shared;
        MESSAGE(std::string(shared ? "shared curve" : "per-pixel curves")
                << ", noisy sweep: quadrature bias at 3 m/s, worst " << before << " -> " << after
                << " m/s (rms after " << after_ms << ")");
        CHECK(before > 0.6);
        // The sweep noise, 2e-4 of |M| per reading, enters the fitted o(phi) as
        // about 2e-4 sqrt(17 / readings) (17 coefficients of order 8): 7.4e-6
        // pooled over 12288 readings (0.025 m/s), 1.0e-4 from one pixel's 64
        // (0.34 m/s). Shared curves are the choice when the leak is common to
        // the sensor; per-pixel ones need far longer sweeps.
        const double predicted = 2e-4 * std::sqrt(17.0 / (shared ? steps * W * H : steps)) /
                                 std::fabs(plan.ratio_per_mps());
        MESSAGE("predicted rms from the sweep noise: " << predicted << " m/s");
        CHECK(after_ms < 1.5 * predicted + 0.002); // + the drift residual at 3 m/s
        CHECK(after_ms > 0.5 * predicted); // the sweep noise is visible: the test measures it
        if (shared) CHECK(after < 0.08);
    }
    // images of the wrong size are refused with the frame named
    image_buffer<float> small(4, 4);
    std::vector<static_sweep_frame> bad = f0;
    bad[3].homodyne_0 = small.view();
    CHECK_THROWS_WITH_AS(fit_static_offsets(bad), doctest::Contains("frame 3 homodyne_0"),
                         domain_error);
    CHECK_THROWS_AS(fit_static_offsets(std::vector<static_sweep_frame>{}), calibration_error);
}
