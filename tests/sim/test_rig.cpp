// The rig's hidden physics (dtof/sim/rig.hpp): a rendered pixel with the
// square_ish waveforms, an exposure error, the pixel's reference delay and
// gain, against a brute-force integration of the truncated waveforms written
// here (not the library's correlation); the maps are seeded and fixed; the
// flat target is where it was put.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "dtof/core/constants.hpp"
#include "dtof/layout/sequential.hpp"
#include "dtof/sim/sim.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

struct wave {
    std::vector<harmonic> h;
    // sum_n h_n cos(n x + phase_n)
    double at(double x) const {
        double s = 0.0;
        for (std::size_t n = 1; n <= h.size(); ++n)
            s += h[n - 1].amplitude * std::cos(static_cast<double>(n) * x + h[n - 1].phase_rad);
        return s;
    }
};

struct brute_result {
    double difference = 0.0; ///< integral of f(t + tau) s(t)
    double total = 0.0;      ///< integral of s(t)
};

/// Midpoint rule over [t0, t0 + T_true] of the pixel's reference f(t + tau)
/// times the received light, L(t) = 2 s(t) for a co-located source.
brute_result brute_force(const wave& light, const wave& sensor, double modulation_depth,
                         double contrast, double f_g, double f_j, double psi, double tau, double t0,
                         double T_true, double a, double b, double range0, double range_rate,
                         int points) {
    brute_result r;
    const double h = T_true / points;
    for (int i = 0; i < points; ++i) {
        const double t = t0 + (i + 0.5) * h;
        const double L = 2.0 * (range0 + range_rate * (t - t0));
        const double tr = t - L / speed_of_light;
        const double g = 1.0 + modulation_depth * light.at(two_pi * f_g * tr);
        const double s = a * g + b;
        const double f = contrast * sensor.at(two_pi * f_j * (t + tau) + psi);
        r.difference += f * s * h;
        r.total += s * h;
    }
    return r;
}

device mini_device() {
    const auto p = mini();
    return {p.camera, p.sensor, p.light};
}

} // namespace

TEST_CASE("the maps: seeded, bounded, the same for every capture of a rig") {
    rig r = square_ish_rig();
    const auto d1 = fixed_pattern_map(r, 24, 18), d2 = fixed_pattern_map(r, 24, 18);
    const auto g1 = gain_map(r, 24, 18);
    CHECK(d1.pixels == d2.pixels);
    float lo = 1, hi = -1, glo = 2, ghi = 0;
    for (float v : d1.pixels)
        lo = std::min(lo, v), hi = std::max(hi, v);
    for (float v : g1.pixels)
        glo = std::min(glo, v), ghi = std::max(ghi, v);
    CHECK(lo >= -0.1f);
    CHECK(hi <= 0.1f);
    CHECK(hi - lo > 0.15f); // spread over the range, not constant
    CHECK(glo >= 1.0f - 0.02f);
    CHECK(ghi <= 1.0f + 0.02f);
    CHECK(ghi - glo > 0.03f);
    r.fixed_pattern_seed = 7;
    CHECK(fixed_pattern_map(r, 24, 18).pixels != d1.pixels);
    // the ideal rig hides nothing
    for (float v : fixed_pattern_map(ideal_rig(), 24, 18).pixels)
        CHECK(v == 0.0f);
    for (float v : gain_map(ideal_rig(), 24, 18).pixels)
        CHECK(v == 1.0f);
    CHECK_THROWS_AS(rig_preset("squareish"), dtof::domain_error);
    rig bad = square_ish_rig();
    bad.sensor_harmonics[0].amplitude = 0.9;
    CHECK_THROWS_AS(validate(bad), dtof::domain_error);
}

TEST_CASE("square_ish rig: a pixel's A - B and A + B against brute-force integration") {
    // A low-frequency plan (k = 20, l = 21 periods per exposure) so that a
    // 2e5-point midpoint rule resolves the 5th harmonic (2000 points a period).
    device dev = mini_device();
    dev.light.photons_per_s_at_1m *= 1000.0; // about 1e4 electrons in a 1 us exposure
    dev.hidden = square_ish_rig();
    dev.hidden.exposure_error = 3e-4;
    dev.hidden.gain_spread = 0.05;
    const double T = 1e-6, f_g = 20e6, f_h = 21e6;
    capture_meta meta;
    meta.width = dev.camera.width;
    meta.height = dev.camera.height;
    meta.exposure_s = T;
    meta.illumination_hz = f_g;
    meta.layout = "sequential";
    const auto sub = [](double f, double psi, double start, int plane) {
        subframe s;
        s.sensor_frequency_hz = f;
        s.phase_rad = psi;
        s.start_s = start;
        s.plane = plane;
        return s;
    };
    meta.subframes = {sub(f_h, 0.7, 0.0, 0), sub(f_g, 1.9, 3e-6, 1),
                      sub(f_g + 4000.0, 5.0, 6e-6, 2)};
    const double distance = 1.25, speed = -3.0; // moving away
    const scene sc = flat_target(distance, speed, 0.6);
    render_options opt;
    opt.noise = false;
    opt.supersampling = 1;
    const auto out = render(sc, dev, meta, sequential{}, opt);

    const auto delay = fixed_pattern_map(dev.hidden, meta.width, meta.height);
    const auto gain = gain_map(dev.hidden, meta.width, meta.height);
    const wave light{dev.hidden.illumination_harmonics}, sensor{dev.hidden.sensor_harmonics};
    const double dark = dev.sensor.dark_current_e_per_s * T * (1 + dev.hidden.exposure_error);
    int checked = 0;
    for (const auto& [x, y] : {std::pair{17, 5}, std::pair{3, 14}, std::pair{12, 9}}) {
        CAPTURE(x);
        CAPTURE(y);
        const double delta = delay(x, y), g = gain(x, y);
        CHECK(delta != 0.0);
        const vec3 n = dev.camera.ray(x, y);
        for (std::size_t j = 0; j < meta.subframes.size(); ++j) {
            CAPTURE(j);
            const auto& sf = meta.subframes[j];
            // the plate at the exposure's start: range along the ray and its rate
            const double z = distance - speed * sf.start_s;
            const double range = z / n.z, range_rate = -speed / n.z;
            const double qe = dev.sensor.quantum_efficiency;
            const double a = qe * dev.light.photons_per_s_at_1m * 0.6 * n.z / (range * range);
            const double b = qe * dev.light.ambient_photons_per_s * 0.6;
            const double tau = delta / (two_pi * f_g); // the pixel's reference is f(t + tau)
            const auto bf = brute_force(
                light, sensor, dev.light.modulation_depth, dev.sensor.demodulation_contrast, f_g,
                sf.sensor_frequency_hz, sf.phase_rad, tau, sf.start_s,
                T * (1 + dev.hidden.exposure_error), a, b, range, range_rate, 200000);
            const std::size_t i = static_cast<std::size_t>(y) * meta.width + x;
            const double rendered = out.cap.raw.plane(sf.plane)[i];
            const double rendered_sum = out.cap.intensity.plane(sf.plane)[i];
            const double scale = g * a * T * 0.5; // the size of a full-contrast A - B
            CHECK(std::fabs(rendered - g * bf.difference) <= 2e-6 * scale + 1e-3);
            CHECK(rendered_sum ==
                  doctest::Approx(g * bf.total + 2.0 * dark).epsilon(2e-6)); // A + B, dark in both
            if (sf.sensor_frequency_hz != f_h) {
                // the sign matters: a reference delayed instead is far off
                const auto wrong = brute_force(
                    light, sensor, dev.light.modulation_depth, dev.sensor.demodulation_contrast,
                    f_g, sf.sensor_frequency_hz, sf.phase_rad, -tau, sf.start_s,
                    T * (1 + dev.hidden.exposure_error), a, b, range, range_rate, 20000);
                CHECK(std::fabs(rendered - g * wrong.difference) > 1e3 * (2e-6 * scale));
            }
            ++checked;
        }
    }
    CHECK(checked == 9);

    SUBCASE("without the delay the rendering differs by what the delay explains") {
        device d0 = dev;
        d0.hidden.fixed_pattern_max_rad = 0.0;
        const auto out0 = render(sc, d0, meta, sequential{}, opt);
        const std::size_t i = 5 * meta.width + 17;
        CHECK(out0.cap.raw.plane(1)[i] != doctest::Approx(out.cap.raw.plane(1)[i]).epsilon(1e-4));
        CHECK(out0.cap.intensity.plane(1)[i] ==
              doctest::Approx(out.cap.intensity.plane(1)[i]).epsilon(1e-6));
    }
}

TEST_CASE("the ideal rig renders exactly what a device without a rig renders") {
    device a = mini_device(), b = mini_device();
    b.hidden = ideal_rig();
    meta_request r;
    r.plan = make_plan(30e6, 1.5e-3);
    r.width = a.camera.width;
    r.height = a.camera.height;
    const auto meta = make_meta(r);
    render_options o;
    o.noise = false;
    const auto sc = make_scene("wall", target_settings{1.7, std::nullopt});
    CHECK(render(sc, a, meta, sequential{}, o).cap.raw.pixels ==
          render(sc, b, meta, sequential{}, o).cap.raw.pixels);
}

TEST_CASE("flat targets: distance and radial speed as asked, errors named") {
    device d = mini_device();
    capture_meta meta;
    meta.width = d.camera.width;
    meta.height = d.camera.height;
    const auto sc = make_scene("plane", target_settings{1.25, -3.0});
    const double t = 0.01;
    const auto truth = render_truth(sc, d, meta, t);
    const vec3 n = d.camera.ray(12, 9);
    CHECK(truth.depth_m(12, 9) == doctest::Approx((1.25 + 3.0 * t) / n.z).epsilon(1e-6));
    CHECK(truth.velocity_mps(12, 9) == doctest::Approx(-3.0 / n.z).epsilon(1e-6));
    const auto wall =
        render_truth(make_scene("wall", target_settings{2.5, std::nullopt}), d, meta, 0);
    CHECK(wall.velocity_mps(12, 9) == 0.0f);
    CHECK(wall.depth_m(12, 9) == doctest::Approx(2.5 / n.z).epsilon(1e-6));
    CHECK_THROWS_WITH_AS(make_scene("wall", target_settings{2.0, 1.0}), doctest::Contains("static"),
                         dtof::domain_error);
    CHECK_THROWS_WITH_AS(make_scene("fan", target_settings{2.0, std::nullopt}),
                         doctest::Contains("no flat target"), dtof::domain_error);
    CHECK_THROWS_AS(flat_target(-1.0), dtof::domain_error);
}

TEST_CASE("a positive fixed-pattern delta_p: the pixel reads its phase delta_p late") {
    // Sine waveforms, a static wall, the homodyne pair psi = 0 and pi/2 at
    // once: phibar = atan2(-m_90, m_0) (model.md) grows by delta_p.
    device plain = mini_device();
    device delayed = plain;
    delayed.hidden.fixed_pattern_max_rad = 0.3;
    capture_meta meta;
    meta.width = plain.camera.width;
    meta.height = plain.camera.height;
    meta.exposure_s = 1.5e-3;
    meta.illumination_hz = 30e6;
    meta.layout = "sequential";
    subframe m0, m90;
    m0.sensor_frequency_hz = m90.sensor_frequency_hz = 30e6;
    m90.phase_rad = pi / 2;
    m90.plane = 1;
    meta.subframes = {m0, m90};
    render_options o;
    o.noise = false;
    o.supersampling = 1;
    const auto sc = make_scene("wall", target_settings{1.6, std::nullopt});
    const auto a = render(sc, plain, meta, sequential{}, o);
    const auto b = render(sc, delayed, meta, sequential{}, o);
    const auto delta = fixed_pattern_map(delayed.hidden, meta.width, meta.height);
    double worst = 0.0;
    for (int y = 0; y < meta.height; ++y)
        for (int x = 0; x < meta.width; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * meta.width + x;
            const double pa = std::atan2(-a.cap.raw.plane(1)[i], a.cap.raw.plane(0)[i]);
            const double pb = std::atan2(-b.cap.raw.plane(1)[i], b.cap.raw.plane(0)[i]);
            const double d = std::remainder(pb - pa, two_pi);
            worst = std::max(worst, std::fabs(d - delta(x, y)));
        }
    MESSAGE("largest |phase change - delta_p| = " << worst << " rad");
    CHECK(worst < 1e-5);
}
