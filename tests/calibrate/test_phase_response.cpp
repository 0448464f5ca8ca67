#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <dtof/calibrate/phase_response.hpp>
#include <dtof/estimate/phase.hpp>

#include "rig.hpp"

using namespace dtof;

namespace {

const frequency_plan plan = make_plan(30e6, 1.5e-3);

// Square-ish modulation: harmonics 1, 3, 5, 7 in the sensor, 1, 3, 5 and an
// even 2 in the illumination (a duty cycle slightly off one half).
harmonic_signal<5> illumination() {
    auto g = square_wave<5>(1.0);
    g.coefficients[1] = {0.05, 0.3};
    return g;
}
const auto cam = rig::camera(plan, square_wave<7>(), illumination(), 0.0);

double measured_phase(const rig::readings& r) {
    return homodyne_phase(r.m0, r.m90).phase_rad;
}

// Depth error [m] of a phase error, wrapped.
double depth_error(double phase, double truth) {
    return depth_of_phase(plan, wrap_signed(phase - truth));
}

struct errors {
    double worst = 0, rms = 0;
};

// Worst and rms depth error over 2000 static targets spread over the whole
// unambiguous range (none at a sweep phase), corrected by `correct`.
template <class Correct>
errors depth_errors(Correct&& correct, double sensor_delay = 0.0) {
    auto c = cam;
    c.sensor_delay_rad = sensor_delay;
    errors e;
    const int n = 2000;
    for (int i = 0; i < n; ++i) {
        const double d = plan.unambiguous_range_m() * (i + 0.618) / n;
        const double err = depth_error(
            correct(measured_phase(c.read(received_light::colocated(0.7, 1.0, d, 0.0)))),
            wrap_phase(phase_of_depth(plan, d)));
        e.worst = std::max(e.worst, std::fabs(err));
        e.rms += err * err;
    }
    e.rms = std::sqrt(e.rms / n);
    return e;
}

std::vector<phase_sample> sweep(int steps, double sigma, rig::gaussian& g, double distance = 1.2) {
    std::vector<phase_sample> s;
    for (int j = 0; j < steps; ++j) {
        const double theta = two_pi * j / steps;
        auto r = cam.read(cam.swept_target(distance, theta));
        if (sigma > 0) r = rig::noisy(r, sigma, g);
        s.push_back({measured_phase(r), cam.true_phase(distance, theta)});
    }
    return s;
}

double magnitude() {
    const auto r = cam.read(cam.swept_target(1.2, 0.0));
    return std::hypot(r.m0, r.m90);
}

} // namespace

TEST_CASE("phase response of square-wave modulation: depth error before and after") {
    rig::gaussian g(3);
    const auto samples = sweep(64, 0.0, g);
    const errors raw = depth_errors([](double m) { return m; });

    phase_response_options fourier;
    const auto f = phase_response::fit(samples, fourier);
    const errors after_fourier = depth_errors([&](double m) { return f.correct(m); });

    phase_response_options poly;
    poly.model = phase_model::polynomial;
    poly.order = 5;
    const auto p5 = phase_response::fit(samples, poly);
    const errors after_p5 = depth_errors([&](double m) { return p5.correct(m); });
    poly.order = 15;
    const auto p15 = phase_response::fit(samples, poly);
    const errors after_p15 = depth_errors([&](double m) { return p15.correct(m); });

    MESSAGE("depth error over 0..5 m, worst (rms) [mm]: raw "
            << raw.worst * 1e3 << " (" << raw.rms * 1e3 << "), fourier order 12 "
            << after_fourier.worst * 1e3 << " (" << after_fourier.rms * 1e3 << "), polynomial 5 "
            << after_p5.worst * 1e3 << " (" << after_p5.rms * 1e3 << "), polynomial 15 "
            << after_p15.worst * 1e3 << " (" << after_p15.rms * 1e3 << ")");
    CHECK(raw.worst > 0.03); // centimetres of wiggling
    CHECK(after_fourier.worst < 1e-4);
    CHECK(after_fourier.worst < raw.worst / 300);
    // the paper's fifth-order polynomial cannot follow an error with four periods per turn
    CHECK(after_p5.worst > 10 * after_fourier.worst);
    CHECK(after_p15.worst > after_fourier.worst);
}

TEST_CASE("phase response from a noisy sweep") {
    // read noise 1e-3 of |M| per reading: 1e-3 rad, 0.8 mm, of phase noise per sample
    rig::gaussian g(4);
    const double sigma = 1e-3 * magnitude();
    for (int steps : {64, 256}) {
        const auto f = phase_response::fit(sweep(steps, sigma, g));
        const errors e = depth_errors([&](double m) { return f.correct(m); });
        // a 25-coefficient fit to `steps` samples of 0.8 mm noise: 0.8 sqrt(25 / steps) mm rms
        const double predicted = depth_of_phase(plan, 1e-3) * std::sqrt(25.0 / steps);
        MESSAGE(steps << " noisy steps: depth error worst " << e.worst * 1e3 << " mm, rms "
                      << e.rms * 1e3 << " mm (predicted rms " << predicted * 1e3 << " mm)");
        CHECK(e.rms < 2.0 * predicted);
        CHECK(e.worst < (steps == 64 ? 3e-3 : 1.2e-3));
    }
}

TEST_CASE("fixed-pattern phase offsets over a sensor: shared curve with per-pixel offsets") {
    // 16 x 12 pixels, each delaying its modulation by up to +-0.05 rad (4 cm),
    // viewing a tilted plane at known distances; 64 generator phase steps,
    // read noise 1e-3 of |M|.
    const int W = 16, H = 12, steps = 64;
    rig::gaussian g(8);
    std::vector<double> delay(W * H);
    for (auto& d : delay)
        d = g.uniform(-0.05, 0.05);
    auto distance = [](int x, int y) { return 1.5 + 0.004 * x + 0.006 * y; };
    const double sigma = 1e-3 * magnitude();
    std::vector<image_buffer<float>> measured(steps, {W, H}), truth(steps, {W, H});
    for (int j = 0; j < steps; ++j)
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                auto c = cam;
                c.sensor_delay_rad = delay[y * W + x];
                const double theta = two_pi * j / steps;
                measured[j](x, y) = static_cast<float>(measured_phase(
                    rig::noisy(c.read(c.swept_target(distance(x, y), theta)), sigma, g)));
                truth[j](x, y) = static_cast<float>(c.true_phase(distance(x, y), theta));
            }
    measured[5](3, 4) = NAN; // a missing reading
    std::vector<phase_sweep_frame> frames;
    for (int j = 0; j < steps; ++j)
        frames.push_back({measured[j].view(), truth[j].view()});

    double mean_delay = 0;
    for (double d : delay)
        mean_delay += d / (W * H);

    for (auto scope : {calibration_scope::shared, calibration_scope::per_pixel}) {
        phase_calibration_options options;
        options.scope = scope;
        const auto cal = fit_phase_calibration(frames, options);
        CHECK(cal.uncalibrated_pixels() == 0);
        double offset_error = 0, before = 0, after = 0, after_ms = 0;
        int n = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const double delta = delay[y * W + x];
                if (scope == calibration_scope::shared)
                    offset_error = std::max(offset_error, std::fabs(cal.fixed_pattern_offset(x, y) -
                                                                    (delta - mean_delay)));
                auto c = cam;
                c.sensor_delay_rad = delta;
                for (int i = 0; i < 25; ++i) {
                    const double d = 0.1 + 0.193 * i; // targets off the calibration plane
                    const double m =
                        measured_phase(c.read(received_light::colocated(0.5, 0.5, d, 0.0)));
                    const double t = wrap_phase(phase_of_depth(plan, d));
                    before = std::max(before, std::fabs(depth_error(m, t)));
                    const double e = depth_error(cal.correct_phase(x, y, m), t);
                    after = std::max(after, std::fabs(e));
                    after_ms += e * e;
                    ++n;
                }
            }
        after_ms = std::sqrt(after_ms / n);
        const bool shared = scope == calibration_scope::shared;
        MESSAGE(std::string(shared ? "shared curve + offsets" : "per-pixel curves")
                << ": depth error worst " << before * 1e3 << " -> " << after * 1e3 << " mm (rms "
                << after_ms * 1e3 << " mm)"
                << (shared ? ", worst offset error " + std::to_string(offset_error) + " rad"
                           : std::string()));
        CHECK(before > 0.05);
        if (shared) {
            CHECK(offset_error < 6e-4); // 1e-3 rad noise / sqrt(64 frames) = 1.25e-4 rms
            CHECK(after < 5e-4);
        } else {
            CHECK(after < 3e-3); // each pixel's 25 coefficients from its own 64 noisy samples
        }
    }
    // the image correction agrees with the per-pixel call and keeps NaN
    const auto cal = fit_phase_calibration(frames);
    const auto corrected = cal.correct(measured[5].view());
    CHECK(std::isnan(corrected(3, 4)));
    CHECK(corrected(7, 2) ==
          doctest::Approx(cal.correct_phase(7, 2, measured[5](7, 2))).epsilon(1e-6));
}

TEST_CASE("phase calibration refuses what it cannot fit") {
    rig::gaussian g(1);
    auto samples = sweep(64, 0.0, g);
    samples.resize(20); // a third of the circle
    phase_response_options order4;
    order4.order = 4;
    CHECK_THROWS_WITH_AS(phase_response::fit(samples, order4), doctest::Contains("gap"),
                         calibration_error);
    CHECK_THROWS_WITH_AS(phase_response::fit(samples), doctest::Contains("cannot determine 25"),
                         calibration_error);
    const phase_response none;
    CHECK(std::isnan(none.correct(1.0)));
    image_buffer<float> a(4, 3), b(3, 4);
    const std::vector<phase_sweep_frame> bad{{a.view(), b.view()}};
    CHECK_THROWS_AS(fit_phase_calibration(bad), domain_error);
    CHECK_THROWS_AS(phase_calibration(4, 3, std::vector<phase_response>(5), {}), calibration_error);
}
