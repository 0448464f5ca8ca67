// The renderer and the sensor against independent computation: raw samples
// against brute-force integration of the signals, noise against the Poisson
// + read-noise + quantisation variance, layouts honoured through the policy.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <numeric>

#include "../core/brute_force.hpp"
#include "dtof/estimate/ratio.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/sim/sim.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

device small_device(int w = 32, int h = 24) {
    auto p = pmd19k();
    p.camera.width = w;
    p.camera.height = h;
    p.camera.intrinsics = {28.0, (w - 1) / 2.0, (h - 1) / 2.0};
    return {p.camera, p.sensor, p.light};
}

capture_meta meta_for(const device& d, plan_kind plan, const std::string& layout,
                      bool simultaneous = false) {
    meta_request r;
    r.plan = make_plan(30e6, 1.5e-3);
    r.subframes = plan;
    r.layout = layout;
    r.width = d.camera.width;
    r.height = d.camera.height;
    r.timing.spacing_s = 3e-3;
    r.timing.simultaneous = simultaneous;
    r.camera = d.camera.intrinsics;
    return make_meta(r);
}

/// A layout of the test's own: raw sample (x, y) looks at sensor-0 pixel (x + 3, y).
struct shifted_by_three {
    int subframe_at(const capture_meta& m, int plane, int, int) const {
        for (std::size_t j = 0; j < m.subframes.size(); ++j)
            if (m.subframes[j].plane == plane) return static_cast<int>(j);
        return -1;
    }
    std::array<double, 2> scene_position(const capture_meta&, int, int x, int y) const {
        return {x + 3.0, static_cast<double>(y)};
    }
    void validate(const capture_meta&, int) const {}
};

} // namespace

TEST_CASE("plans are laid out in time and on the sensors as documented") {
    const auto d = small_device();
    const auto plan = make_plan(30e6, 1.5e-3);
    auto seq = meta_for(d, plan_kind::quadrature, "sequential");
    REQUIRE(seq.subframes.size() == 4);
    for (int j = 0; j < 4; ++j) {
        CHECK(seq.subframes[j].plane == j);
        CHECK(seq.subframes[j].start_s == doctest::Approx(3e-3 * j));
        // phase-synchronous: (f_h - f_g) t_j = (l - k) t_j / T is a whole number of cycles
        const double beat =
            (seq.subframes[j].sensor_frequency_hz - seq.illumination_hz) * seq.subframes[j].start_s;
        CHECK(std::fabs(beat - std::nearbyint(beat)) < 1e-6);
    }
    CHECK(seq.subframes[0].sensor_frequency_hz ==
          doctest::Approx(plan.heterodyne_hz()).epsilon(1e-15));
    CHECK(seq.subframes[1].sensor_frequency_hz ==
          doctest::Approx(plan.illumination_hz()).epsilon(1e-15));
    CHECK(seq.subframes[3].phase_rad == doctest::Approx(pi / 2));

    auto cb = meta_for(d, plan_kind::three, "checkerboard");
    CHECK(cb.plane_count() == 2);
    CHECK(cb.subframes[0].pixels == pixel_set::even);
    CHECK(cb.subframes[1].pixels == pixel_set::odd);
    CHECK(cb.subframes[0].start_s == cb.subframes[1].start_s);
    CHECK(cb.subframes[2].start_s == doctest::Approx(3e-3));
    layout_of(cb).validate(cb, cb.plane_count());

    auto dual = meta_for(d, plan_kind::quadrature, "dual_sensor");
    CHECK(dual.subframes[0].sensor == 0);
    CHECK(dual.subframes[1].sensor == 1);
    CHECK(dual.subframes[1].start_s == dual.subframes[0].start_s);
    CHECK(dual.subframes[2].start_s == doctest::Approx(3e-3));
    CHECK(dual.registration.has_value());
    auto simul = meta_for(d, plan_kind::quadrature, "dual_sensor", true);
    for (const auto& s : simul.subframes)
        CHECK(s.start_s == 0.0);
    // a layout nobody registered: the registry's error, naming the known ones
    CHECK_THROWS_WITH_AS(meta_for(d, plan_kind::three, "row_interleaved"),
                         doctest::Contains("unknown sensor layout \"row_interleaved\""),
                         dtof::layout_error);
}

TEST_CASE("a noise-free sample equals brute-force integration of the two buckets' signals") {
    // one pixel looking at a fronto-parallel plate approaching at 7 m/s
    device d = small_device(1, 1);
    d.camera.intrinsics = {28.0, 0.0, 0.0}; // pixel (0, 0) looks along the optical axis
    d.light.ambient_photons_per_s = 3e6;
    d.sensor.dark_current_e_per_s = 0.0;
    scene sc;
    plate p;
    p.path = trajectory::uniform({0, 0, 1.3}, {0, 0, -7.0});
    p.albedo = albedo_pattern::plain(0.5);
    sc.add("plate", p);
    const auto meta = meta_for(d, plan_kind::three, "sequential");
    render_options o;
    o.noise = false;
    const auto sim = render(sc, d, meta, sequential{}, o);
    const double qe = d.sensor.quantum_efficiency;
    for (int j = 0; j < 3; ++j) {
        CAPTURE(j);
        const auto& sf = meta.subframes[static_cast<std::size_t>(j)];
        const double z = 1.3 - 7.0 * sf.start_s;
        const double a = qe * d.light.photons_per_s_at_1m * 0.5 / (z * z); // lit head-on, 1 / d^2
        dtof_test::bf_problem bp{};
        bp.f_sensor = sf.sensor_frequency_hz;
        bp.psi = sf.phase_rad;
        bp.f_illum = meta.illumination_hz;
        bp.t0 = sf.start_s;
        bp.T = meta.exposure_s;
        bp.sensor = {{d.sensor.demodulation_contrast, 0.0L}};
        bp.illum = {{d.light.modulation_depth, 0.0L}};
        bp.illum_dc = 1.0L;
        bp.a = a;
        bp.b = qe * d.light.ambient_photons_per_s * 0.5;
        bp.L0 = 2.0L * z;
        bp.Ldot = -14.0L;
        const long double diff = dtof_test::brute_force(bp, 90000);
        const long double total = dtof_test::brute_force(bp, 90000, false);
        CHECK(sim.cap.raw.plane(j)[0] == doctest::Approx(static_cast<double>(diff)).epsilon(2e-6));
        CHECK(sim.cap.intensity.plane(j)[0] ==
              doctest::Approx(static_cast<double>(total)).epsilon(1e-6));
    }
}

TEST_CASE("the renderer goes through the layout policy: a shifted layout shifts the image") {
    const auto d = small_device();
    const auto sc = make_scene("box");
    const auto meta = meta_for(d, plan_kind::three, "sequential");
    render_options o;
    o.noise = false;
    o.supersampling = 2;
    const auto plain = render(sc, d, meta, sequential{}, o);
    const auto shifted = render(sc, d, meta, shifted_by_three{}, o);
    const int W = meta.width;
    int compared = 0;
    for (int p = 0; p < 3; ++p)
        for (int y = 0; y < meta.height; ++y)
            for (int x = 0; x + 3 < W; ++x) {
                CHECK(shifted.cap.raw.plane(p)[y * W + x] == plain.cap.raw.plane(p)[y * W + x + 3]);
                ++compared;
            }
    CHECK(compared > 1000);
    // and the run-time layout of the registry renders like the concrete one
    const auto via_registry = render(sc, d, meta, layout_of(meta), o);
    CHECK(via_registry.cap.raw.pixels == plain.cap.raw.pixels);
}

TEST_CASE("sensor noise: same seed same capture, and the variance of A - B is A + B + 2 read^2 + 2 "
          "q^2 / 12") {
    device d = small_device(96, 72);
    d.camera.intrinsics = {84.0, 47.5, 35.5};
    const auto sc = make_scene("wall");
    const auto meta = meta_for(d, plan_kind::three, "sequential");
    render_options quiet;
    quiet.noise = false;
    render_options noisy;
    noisy.seed = 5;
    const auto exact = render(sc, d, meta, sequential{}, quiet);
    const auto a = render(sc, d, meta, sequential{}, noisy);
    const auto b = render(sc, d, meta, sequential{}, noisy);
    noisy.seed = 6;
    const auto c = render(sc, d, meta, sequential{}, noisy);
    CHECK(a.cap.raw.pixels == b.cap.raw.pixels);
    CHECK(a.cap.raw.pixels != c.cap.raw.pixels);

    // normalised residuals (noisy - expected) / predicted sigma: mean 0, variance 1
    const double q = d.sensor.gain_e_per_dn;
    double s1 = 0, s2 = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < exact.cap.raw.pixels.size(); ++i) {
        const double mean_sum = exact.cap.intensity.pixels[i]; // A + B with dark current
        const double var =
            mean_sum + 2 * d.sensor.read_noise_e * d.sensor.read_noise_e + 2 * q * q / 12.0;
        const double z = (a.cap.raw.pixels[i] - exact.cap.raw.pixels[i]) / std::sqrt(var);
        s1 += z;
        s2 += z * z;
        ++n;
    }
    const double mean = s1 / n, var = s2 / n - mean * mean;
    CHECK(std::fabs(mean) < 5.0 / std::sqrt(static_cast<double>(n)));
    CHECK(var == doctest::Approx(1.0).epsilon(5.0 * std::sqrt(2.0 / n)));
}

TEST_CASE("a bucket never reports more than the full well, and bright close targets reach it") {
    device d = small_device();
    scene sc;
    plate p;
    p.path = trajectory::fixed({0, 0, 0.3}); // 11 x brighter than at 1 m
    p.albedo = albedo_pattern::plain(0.9);
    sc.add("plate", p);
    const auto meta = meta_for(d, plan_kind::three, "sequential");
    for (bool noise : {false, true}) {
        render_options o;
        o.noise = noise;
        const auto s = render(sc, d, meta, sequential{}, o);
        REQUIRE(s.cap.meta.full_well_e.has_value());
        const double capacity = *s.cap.meta.full_well_e;
        CHECK(capacity ==
              doctest::Approx(std::min(d.sensor.full_well_e, 4095 * d.sensor.gain_e_per_dn)));
        int full = 0;
        for (std::size_t i = 0; i < s.cap.raw.pixels.size(); ++i) {
            const double sum = s.cap.intensity.pixels[i], diff = s.cap.raw.pixels[i];
            const double fuller = 0.5 * (sum + std::fabs(diff));
            CHECK(fuller <= capacity + 1e-6 * capacity + 4.0 * d.sensor.read_noise_e +
                                d.sensor.gain_e_per_dn);
            full += fuller > 0.99 * capacity;
        }
        CHECK(full > 100);
    }
}

TEST_CASE("an exposure error breaks orthogonality: a static wall reads v = -eps c / (2 f_g T)") {
    // heterodyne over T (1 + eps): the beat integrates to about (T eps / 2) cos(phi)
    // while the homodyne gives (T / 2) cos(phi), so r ~ eps and v ~ -eps D c / (2 w_g).
    device d = small_device();
    d.hidden.exposure_error = 2e-4;
    const auto sc = make_scene("wall");
    const auto meta = meta_for(d, plan_kind::three, "sequential", true); // all at t = 0
    render_options o;
    o.noise = false;
    const auto s = render(sc, d, meta, sequential{}, o);
    const auto plan = make_plan(30e6, 1.5e-3);
    const double expected =
        -2e-4 * speed_of_light / (2.0 * plan.illumination_hz() * plan.exposure_s());
    const int W = meta.width, x = W / 2, y = meta.height / 2;
    const double h = s.cap.raw.plane(0)[y * W + x], m = s.cap.raw.plane(1)[y * W + x];
    const double v = dtof::velocity_of_ratio(plan, h / m);
    CHECK(v == doctest::Approx(expected).epsilon(0.02));
    CHECK(std::fabs(expected) > 0.5); // a static offset a calibration must remove
}

TEST_CASE("truth: mixed pixels are NaN, pure ones carry range, radial speed and amplitude") {
    device d = small_device();
    scene sc;
    plate p;
    p.path = trajectory::uniform({0, 0, 1.0}, {0, 0, -3.0});
    p.half_width_m = 0.2;
    p.half_height_m = 0.2;
    p.albedo = albedo_pattern::plain(0.5);
    sc.add("plate", p).add("wall", wall_at(2.0));
    const auto meta = meta_for(d, plan_kind::three, "sequential", true);
    const auto g = render_truth(sc, d, meta, 0.0, 3);
    const int W = meta.width;
    // the plate's edge at x = 0.2 m: image column cx + F * 0.2 / 1.0 = 15.5 + 5.6 = 21.1
    const int yc = meta.height / 2;
    CHECK(std::isnan(g.depth_m[yc * W + 21])); // the edge runs through this pixel
    CHECK(std::isfinite(g.depth_m[yc * W + 19]));
    CHECK(std::isfinite(g.depth_m[yc * W + 23]));
    CHECK(g.depth_m[yc * W + 23] > 1.9f); // the wall
    // pixel (16, 12), one ray (0.5, 0.5, 28) / |.|: the plate's range Z / n_z and rate -v / n_z
    const auto g1 = render_truth(sc, d, meta, 0.0, 1);
    const double nz = 28.0 / std::sqrt(0.25 + 0.25 + 28.0 * 28.0);
    const std::size_t i = static_cast<std::size_t>(12 * W + 16);
    CHECK(g1.depth_m[i] == doctest::Approx(1.0 / nz).epsilon(1e-6));
    CHECK(g1.velocity_mps[i] == doctest::Approx(3.0 / nz).epsilon(1e-6));
    // nine rays: the amplitude-weighted mean over the pixel, a little farther than its centre
    CHECK(g.depth_m[i] == doctest::Approx(1.0 / nz).epsilon(3e-4));
    const double a = d.sensor.quantum_efficiency * d.light.photons_per_s_at_1m * 0.5 * nz * nz * nz;
    CHECK(g1.amplitude[i] == doctest::Approx(a * d.sensor.demodulation_contrast).epsilon(1e-6));
}

TEST_CASE("a light source beside the camera: L = s + |P - S| and its rate") {
    camera_model cam;
    cam.source = {0.08, -0.02, 0.0};
    plate p;
    p.path = trajectory::uniform({0.0, 0.0, 1.1}, {0.3, 0.0, -4.0});
    p.axes = tilted_frame(0.4, 0.1);
    const vec3 n = cam.ray(100.0, 40.0);
    auto length_at = [&](double t) {
        const auto h = p.intersect(n, t);
        REQUIRE(h);
        const vec3 P = n * h->range_m;
        return h->range_m + norm(P - cam.source);
    };
    const double t = 0.002, dt = 1e-6;
    const auto h = p.intersect(n, t);
    REQUIRE(h);
    const auto path = path_of(cam, n, h->range_m, h->range_rate_mps);
    CHECK(path.length_m == doctest::Approx(length_at(t)).epsilon(1e-14));
    CHECK(path.rate_mps ==
          doctest::Approx((length_at(t + dt) - length_at(t - dt)) / (2 * dt)).epsilon(1e-7));
    CHECK(path.length_m !=
          doctest::Approx(2.0 * h->range_m).epsilon(1e-4)); // not the co-located path
    camera_model colocated;
    const auto c = path_of(colocated, n, h->range_m, h->range_rate_mps);
    CHECK(c.length_m == 2.0 * h->range_m);
    CHECK(c.rate_mps == 2.0 * h->range_rate_mps);
}
