// Sensor layouts compared on one scene (dtof/sim/layout_comparison.hpp): the
// edge-spread width on maps with a known blur, the capture time and velocity
// range from hand-computed slot schedules, and the comparison of the three
// built-in layouts on the slanted moving edge against what the physics says.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>

#include "dtof/layout/registry.hpp"
#include "../../examples/mosaic2x2.hpp"
#include "dtof/sim/layout_comparison.hpp"
#include "dtof/sim/sim.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

constexpr double deg = pi / 180.0;
/// 10-90 % width of a Gaussian-blurred step: 2 x Phi^-1(0.9) sigma.
constexpr double gauss_10_90 = 2.0 * 1.2815515655446004;

/// A two-level map: lo left of the line x = x0 + slope y, hi right of it,
/// blurred perpendicular to it by a Gaussian of std `blur` [pixels], plus
/// Gaussian noise of std `noise`.
image_buffer<float> blurred_edge(int w, int h, double x0, double slope, double blur, double lo,
                                 double hi, double noise = 0.0, unsigned seed = 1) {
    std::mt19937 gen(seed);
    std::normal_distribution<double> n01;
    image_buffer<float> m(w, h, 0.0f);
    const double norm = std::sqrt(1 + slope * slope);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double d = (x - (x0 + slope * y)) / norm;
            const double phi = 0.5 * std::erfc(-d / (blur * std::sqrt(2.0)));
            m(x, y) = static_cast<float>(lo + (hi - lo) * phi + noise * n01(gen));
        }
    return m;
}

} // namespace

TEST_CASE("find_vertical_edge: the line of a two-level map with NaN at the mixed pixels") {
    const double slope = std::tan(5 * deg), x0 = 20.3;
    image_buffer<float> m(48, 40, 0.0f);
    for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x) {
            const double e = x0 + slope * y; // the edge crosses the row here
            m(x, y) = x + 0.5 < e ? 1.0f : x - 0.5 > e ? 2.0f : std::nanf("");
        }
    const auto line = find_vertical_edge(m);
    REQUIRE(line);
    CHECK(line->rows == 40u);
    CHECK(line->slope == doctest::Approx(slope).epsilon(0.05));
    CHECK(line->x0 + line->slope * 20 == doctest::Approx(x0 + slope * 20).epsilon(0.005));
    // a map with no edge has none
    CHECK_FALSE(find_vertical_edge(image_buffer<float>(20, 20, 1.0f)));
}

TEST_CASE("measure_edge_spread: the 10-90 % width of a Gaussian blur is 2.563 sigma") {
    const double slope = std::tan(5 * deg);
    image_line line;
    line.x0 = 30.2;
    line.slope = slope;
    line.first_row = 0;
    line.last_row = 47;
    for (double blur : {0.4, 0.8, 1.5}) {
        const auto m = blurred_edge(64, 48, line.x0, slope, blur, 3.0, 13.0);
        const auto e = measure_edge_spread(m, line);
        INFO("blur " << blur << " px");
        REQUIRE(e.measured);
        CHECK(e.low == doctest::Approx(3.0).epsilon(0.01));
        CHECK(e.high == doctest::Approx(13.0).epsilon(0.01));
        CHECK(e.width_px == doctest::Approx(gauss_10_90 * blur).epsilon(0.06));
    }
    // a falling edge (high on the left) has the same width
    const auto falling = blurred_edge(64, 48, line.x0, slope, 0.8, 13.0, 3.0);
    CHECK(measure_edge_spread(falling, line).width_px ==
          doctest::Approx(gauss_10_90 * 0.8).epsilon(0.06));
    // with noise of a tenth of the step on each pixel, still within 10 %
    const auto noisy = blurred_edge(64, 48, line.x0, slope, 1.0, 0.0, 10.0, 1.0, 7);
    const auto en = measure_edge_spread(noisy, line);
    REQUIRE(en.measured);
    CHECK(en.width_px == doctest::Approx(gauss_10_90).epsilon(0.10));
    // noise of half the step: a bin's mean (about 12 pixels) is too noisy to measure
    const auto swamped =
        measure_edge_spread(blurred_edge(64, 48, line.x0, slope, 1.0, 0.0, 10.0, 5.0, 7), line);
    CHECK_FALSE(swamped.measured);
    CHECK(swamped.why_not.find("too noisy") != std::string::npos);
    CHECK(swamped.noise == doctest::Approx(5.0).epsilon(0.15));
    // a flat map has no edge to measure
    CHECK_FALSE(measure_edge_spread(image_buffer<float>(64, 48, 1.0f), line).measured);
}

TEST_CASE("capture time and velocity range from the slot schedule") {
    meta_request r;
    r.plan = make_plan(30e6, 1.5e-3);
    r.width = 8;
    r.height = 6;
    r.timing.spacing_s = 3e-3;
    const double c_over_2fT = speed_of_light / (2 * 30e6 * 1.5e-3); // 3331.2 m/s
    const double c_over_4fg = speed_of_light / (4 * 30e6 * 3e-3);   // 832.8 m/s
    // sequential, three subframes: slots at 0, 3, 6 ms; the last ends at 7.5 ms
    r.layout = "sequential";
    auto m = make_meta(r);
    CHECK(slot_starts(m).size() == 3u);
    CHECK(capture_time_s(m) == doctest::Approx(7.5e-3));
    CHECK(velocity_range_mps(m) == doctest::Approx(c_over_4fg).epsilon(1e-9));
    // checkerboard and dual sensor: two slots, 0 and 3 ms
    for (const char* name : {"checkerboard", "dual_sensor"}) {
        r.layout = name;
        m = make_meta(r);
        CHECK(slot_starts(m).size() == 2u);
        CHECK(capture_time_s(m) == doctest::Approx(4.5e-3));
        CHECK(velocity_range_mps(m) == doctest::Approx(c_over_4fg).epsilon(1e-9));
    }
    // 2.25 ms spacing with slots at 0, 2.25, 4.5 ms: the gcd is 2.25 ms
    r.layout = "sequential";
    r.timing.spacing_s = 2.25e-3;
    m = make_meta(r);
    CHECK(capture_time_s(m) == doctest::Approx(6.0e-3));
    CHECK(velocity_range_mps(m) ==
          doctest::Approx(speed_of_light / (4 * 30e6 * 2.25e-3)).epsilon(1e-9));
    // a hand-made schedule 0, 2, 5 ms: gcd 1 ms, capture 6.5 ms, c / (4 f 1 ms) = 2498 m/s
    m.subframes[1].start_s = 2e-3;
    m.subframes[2].start_s = 5e-3;
    CHECK(capture_time_s(m) == doctest::Approx(6.5e-3));
    CHECK(velocity_range_mps(m) == doctest::Approx(speed_of_light / (4 * 30e6 * 1e-3)));
    // 0, 0.4, 0.8 ms (a spacing shorter than T, on separate sensors): c / (4 f 0.4 ms) =
    // 6246 m/s is above the homodyne null c / (2 f T)
    m.subframes[1].start_s = 0.4e-3;
    m.subframes[2].start_s = 0.8e-3;
    CHECK(velocity_range_mps(m) == doctest::Approx(c_over_2fT));
    // simultaneous: one slot of one exposure; only the homodyne null limits the speed
    r.timing.simultaneous = true;
    m = make_meta(r);
    CHECK(slot_starts(m).size() == 1u);
    CHECK(capture_time_s(m) == doctest::Approx(1.5e-3));
    CHECK(velocity_range_mps(m) == doctest::Approx(c_over_2fT).epsilon(1e-9));
}

namespace {

/// The slanted moving edge at 48 x 36 (the pmd19k's field of view and
/// sensor), the quadrature plan, a bright light (1e7 electrons per exposure
/// from white at 1 m, a full well of 2e7) so that the velocity noise (a few
/// m/s) is well below the 20 m/s step, and no 1 / d^2 fall-off so that the
/// approaching plate keeps its amplitude (the fit's model) between slots.
layout_comparison_request edge_request(double lateral_mps, std::uint64_t seed) {
    auto p = pmd19k();
    p.camera = camera_model{48, 36, pinhole{42.0, 23.5, 17.5}, {}};
    layout_comparison_request q;
    slanted_edge_settings e;
    e.lateral_speed_mps = lateral_mps;
    q.sc = slanted_edge(e);
    q.dev = device{p.camera, p.sensor, p.light};
    q.dev.light.inverse_square_falloff = false;
    set_full_well(q.dev.sensor, 2e7);
    set_light_electrons(q.dev.light, q.dev.sensor, 1e7, p.exposure_s);
    q.capture.plan = make_plan(p.frequency_hz, p.exposure_s);
    q.capture.subframes = plan_kind::quadrature;
    q.capture.width = p.camera.width;
    q.capture.height = p.camera.height;
    q.capture.camera = p.camera.intrinsics;
    q.capture.timing.spacing_s = p.subframe_spacing_s; // 3 ms
    q.render.supersampling = 2;
    q.render.seed = seed;
    q.reconstruct.threads = 2;
    q.reconstruct.max_speed_mps = 60.0;
    return q;
}

const layout_report& report_of(const layout_comparison& c, const std::string& name) {
    for (const auto& l : c.layouts)
        if (l.layout == name) return l;
    FAIL("no report for " << name);
    return c.layouts.front();
}

void describe(const layout_comparison& c) {
    for (const auto& l : c.layouts) {
        const auto& v = l.velocity;
        const auto& d = l.depth;
        MESSAGE(l.layout << ": " << l.estimator << ", capture " << l.capture_time_s * 1e3
                         << " ms, valid " << l.valid_fraction << "; interior " << v.interior.valid
                         << " px: v RMSE " << v.interior.rmse << " sigma "
                         << v.interior.median_sigma << " z " << v.interior.z_std << " CRLB "
                         << v.interior.median_crlb << "; d RMSE " << d.interior.rmse << " sigma "
                         << d.interior.median_sigma << " z " << d.interior.z_std << " CRLB "
                         << d.interior.median_crlb << "; swept " << l.swept_pixels << ", any "
                         << c.swept_any_pixels << ": v RMSE " << v.swept_any.rmse << " d RMSE "
                         << d.swept_any.rmse << "; ESF v " << v.esf.width_px << " d "
                         << d.esf.width_px);
    }
}

} // namespace

TEST_CASE("compare_layouts: noise against the predicted sigma and the bound, capture times, "
          "motion artefacts") {
    const auto c = compare_layouts(edge_request(3.0, 5));
    describe(c);
    REQUIRE(c.layouts.size() == 3u);
    REQUIRE(c.edge);
    CHECK(c.edge->angle_rad() == doctest::Approx(-5 * deg).epsilon(0.2));
    for (const auto& l : c.layouts) {
        INFO(l.layout);
        std::size_t sum = 0;
        for (auto k : l.reasons)
            sum += k;
        CHECK(sum == l.pixels);
        CHECK(l.valid_fraction > 0.9);
        CHECK(l.velocity.interior.valid > 900u);
        // the noise is what the estimator predicts (z-score spread ~1) ...
        CHECK(l.velocity.interior.z_std == doctest::Approx(1.0).epsilon(0.2));
        CHECK(l.depth.interior.z_std == doctest::Approx(1.0).epsilon(0.25));
        // ... and the prediction is the Cramer-Rao bound of the measurements (the fit is efficient)
        CHECK(l.velocity.interior.median_sigma ==
              doctest::Approx(l.velocity.interior.median_crlb).epsilon(0.2));
        CHECK(l.velocity.wraps == 0u);
        CHECK(l.depth.wraps == 0u);
    }
    const auto& seq = report_of(c, "sequential");
    const auto& cb = report_of(c, "checkerboard");
    const auto& dual = report_of(c, "dual_sensor");
    // four slots 3 ms apart against two: 9 ms + T against 3 ms + T
    CHECK(seq.capture_time_s == doctest::Approx(10.5e-3));
    CHECK(cb.capture_time_s == doctest::Approx(4.5e-3));
    CHECK(dual.capture_time_s == doctest::Approx(4.5e-3));
    // the edge sweeps 3 m/s x 9 ms against 3 m/s x 3 ms: more pixels, larger errors there
    CHECK(seq.swept_pixels > 2 * cb.swept_pixels);
    CHECK(seq.swept_pixels == c.swept_any_pixels); // the others' swept pixels are among its own
    CHECK(seq.depth.swept_any.rmse > 1.5 * cb.depth.swept_any.rmse);
    CHECK(seq.velocity.swept_any.rmse > 1.5 * cb.velocity.swept_any.rmse);
    // and elsewhere the errors are the noise
    CHECK(seq.velocity.steady.rmse < seq.velocity.swept_any.rmse);
}

TEST_CASE("compare_layouts: the depth edge's 10-90 % width, sequential sharper than checkerboard "
          "and dual sensor") {
    // the edge stands still in the image (the plate only approaches): no motion blur
    const auto c = compare_layouts(edge_request(0.0, 9));
    describe(c);
    const auto& seq = report_of(c, "sequential");
    const auto& cb = report_of(c, "checkerboard");
    const auto& dual = report_of(c, "dual_sensor");
    CHECK(c.swept_any_pixels == 0u);
    for (const auto* l : {&seq, &cb, &dual}) {
        INFO(l->layout);
        REQUIRE(l->depth.esf.measured);
        CHECK(l->depth.esf.low == doctest::Approx(1.0).epsilon(0.1)); // the plate at 1 m
    }
    // one pixel's aperture: a box of 1 px, 10-90 % = 0.8 px (sampled by 2 x 2 rays)
    CHECK(seq.depth.esf.width_px < 1.0);
    // checkerboard interpolates the other half of its subframes from the neighbours
    CHECK(cb.depth.esf.width_px > seq.depth.esf.width_px + 0.2);
    // the second sensor is resampled through its registration
    CHECK(dual.depth.esf.width_px > seq.depth.esf.width_px + 0.2);
}

TEST_CASE("compare_layouts: an unknown layout is refused, naming the known ones") {
    auto q = edge_request(0.0, 1);
    q.layouts = {"sequential", "zigzag"};
    try {
        (void)compare_layouts(q);
        FAIL("no error for an unknown layout");
    } catch (const layout_error& e) {
        const std::string what = e.what();
        CHECK(what.find("zigzag") != std::string::npos);
        CHECK(what.find("checkerboard") != std::string::npos);
    }
    q.layouts.clear();
    CHECK_THROWS_AS((void)compare_layouts(q), domain_error);
}

TEST_CASE("compare_layouts: a layout the program registers, the 2x2 mosaic, side by side") {
    // one exposure holds all four subframes: nothing sweeps between slots, the
    // capture takes T, and the lattice interpolation widens the depth edge
    layout_registry::global().add<mosaic2x2>(mosaic2x2{}, true);
    auto q = edge_request(3.0, 5);
    q.layouts = {"sequential", "mosaic2x2"};
    const auto c = compare_layouts(q);
    describe(c);
    const auto& seq = report_of(c, "sequential");
    const auto& mosaic = report_of(c, "mosaic2x2");
    CHECK(mosaic.capture_time_s == doctest::Approx(1.5e-3));
    CHECK(mosaic.slot_starts_s.size() == 1u);
    CHECK(mosaic.swept_pixels == 0u);
    CHECK(mosaic.valid_fraction > 0.9);
    CHECK(mosaic.velocity.interior.z_std == doctest::Approx(1.0).epsilon(0.2));
    CHECK(mosaic.velocity.interior.median_sigma ==
          doctest::Approx(mosaic.velocity.interior.median_crlb).epsilon(0.2));
    // at the pixels the edge sweeps in the sequential capture, one exposure errs less
    // in velocity (measured 10.7 against 3.1 m/s); in depth the mosaic's spacing-2
    // interpolation across the edge costs about as much as the sweep (0.29 against 0.20 m)
    CHECK(seq.velocity.swept_any.rmse > 1.5 * mosaic.velocity.swept_any.rmse);
    // and the lattice interpolation widens the depth edge (measured 2.16 against 1.57 px)
    REQUIRE(seq.depth.esf.measured);
    REQUIRE(mosaic.depth.esf.measured);
    CHECK(mosaic.depth.esf.width_px > seq.depth.esf.width_px + 0.2);
}
