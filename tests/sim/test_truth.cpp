// Noise-free simulations, reconstructed by the tool's pipeline, against the
// simulator's truth and against values derived here from the scene's own
// parameters: every layout, both plans, simultaneous and staggered subframes,
// the 99 m/s pellet and the fan's radial speed profile.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include "dtof/layout/registry.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "dtof/sim/sim.hpp"
#include "dtof/sim/write.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

struct setup {
    device dev;
    capture_meta meta;
};

setup make_setup(const std::string& layout, plan_kind plan, bool simultaneous, int w = 80,
                 int h = 60, double focal = 140.0) {
    auto p = pmd19k();
    p.camera.width = w;
    p.camera.height = h;
    p.camera.intrinsics = {focal, (w - 1) / 2.0, (h - 1) / 2.0};
    meta_request r;
    r.plan = make_plan(p.frequency_hz, p.exposure_s);
    r.subframes = plan;
    r.layout = layout;
    r.width = w;
    r.height = h;
    r.timing.spacing_s = p.subframe_spacing_s;
    r.timing.simultaneous = simultaneous;
    r.camera = p.camera.intrinsics;
    return {{p.camera, p.sensor, p.light}, make_meta(r)};
}

reconstruction reconstruct(const simulation& s, const device& /*dev*/, reconstruct_options o = {}) {
    o.threads = 2;
    return dtof::reconstruct(s.cap, o);
}

/// Pixels where the truth satisfies `keep`, shrunk by `erode` pixels (the
/// interpolating layouts mix a pixel with its neighbours).
template <class Keep>
std::vector<bool> mask_of(const ground_truth& g, Keep keep, int erode) {
    const int W = g.width(), H = g.height();
    std::vector<bool> m(static_cast<std::size_t>(W * H));
    for (int i = 0; i < W * H; ++i)
        m[static_cast<std::size_t>(i)] =
            std::isfinite(g.depth_m[static_cast<std::size_t>(i)]) && keep(i);
    for (int e = 0; e < erode; ++e) {
        auto next = m;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                bool ok = m[static_cast<std::size_t>(y * W + x)];
                for (int dy = -1; dy <= 1 && ok; ++dy)
                    for (int dx = -1; dx <= 1 && ok; ++dx) {
                        const int X = x + dx, Y = y + dy;
                        ok = X >= 0 && Y >= 0 && X < W && Y < H &&
                             m[static_cast<std::size_t>(Y * W + X)];
                    }
                next[static_cast<std::size_t>(y * W + x)] = ok;
            }
        m = next;
    }
    return m;
}

scene tilted_target(double speed_mps) {
    scene sc;
    plate p;
    p.path = trajectory::uniform({0.0, 0.0, 1.0}, {0.0, 0.0, -speed_mps});
    p.axes = tilted_frame(0.3, -0.1);
    p.half_width_m = 0.2;
    p.half_height_m = 0.15;
    p.albedo = albedo_pattern::plain(0.6);
    sc.add("target", p).add("wall", wall_at(3.0));
    return sc;
}

struct accuracy {
    std::size_t target = 0, valid = 0;
    double max_velocity_error = 0, max_depth_error = 0;
};

accuracy accuracy_on(const reconstruction& r, const ground_truth& g,
                     const std::vector<bool>& mask) {
    accuracy a;
    for (std::size_t i = 0; i < mask.size(); ++i) {
        if (!mask[i]) continue;
        ++a.target;
        if (r.reason[i] != pixel_reason::ok) continue;
        ++a.valid;
        a.max_velocity_error = std::max(a.max_velocity_error,
                                        std::fabs(double(r.velocity_mps[i]) - g.velocity_mps[i]));
        a.max_depth_error =
            std::max(a.max_depth_error, std::fabs(double(r.depth_m[i]) - g.depth_m[i]));
    }
    return a;
}

} // namespace

TEST_CASE("noise-free planar target: every layout and plan reconstructs to the truth") {
    for (const std::string layout : {"sequential", "checkerboard", "dual_sensor"})
        for (plan_kind plan : {plan_kind::three, plan_kind::quadrature})
            for (bool simultaneous : {true, false}) {
                CAPTURE(layout);
                CAPTURE(plan_name(plan));
                CAPTURE(simultaneous);
                auto st = make_setup(layout, plan, simultaneous);
                // The model fit holds the amplitude constant across subframes; the
                // 1 / d^2 fall-off changes it by 2 v dt / d between staggered
                // subframes, so those captures light every surface as if at 1 m.
                st.dev.light.inverse_square_falloff = simultaneous;
                render_options ro;
                ro.noise = false;
                ro.supersampling = 2;
                const auto s = render(tilted_target(2.0), st.dev, st.meta, layout_of(st.meta), ro);
                reconstruct_options o;
                // the 3-subframe plan captured one after another has several exact
                // solutions within +-150 m/s at most pixels; +-20 m/s leaves one
                if (plan == plan_kind::three && !simultaneous) o.max_speed_mps = 20.0;
                const auto r = reconstruct(s, st.dev, o);
                CHECK(r.used == (simultaneous
                                     ? (plan == plan_kind::three ? estimator_kind::ratio
                                                                 : estimator_kind::quadrature)
                                     : estimator_kind::fit));
                const int erode = layout == "sequential" ? 1 : 2;
                const auto mask = mask_of(
                    s.truth, [&](int i) { return s.truth.depth_m[std::size_t(i)] < 2.0f; }, erode);
                const auto a = accuracy_on(r, s.truth, mask);
                CHECK(a.target > 500);
                CHECK(a.valid >= 0.95 * a.target);
                CHECK(a.max_velocity_error < 1e-3);
                CHECK(a.max_depth_error < 1e-4);
                CHECK(std::fabs(s.truth.velocity_mps[std::size_t(30 * 80 + 40)] - 2.0) <
                      0.01); // approaching: positive
            }
}

TEST_CASE("the 3-subframe plan captured one after another is ambiguous, and says so") {
    auto st = make_setup("sequential", plan_kind::three, false);
    st.dev.light.inverse_square_falloff = false;
    render_options ro;
    ro.noise = false;
    const auto s = render(tilted_target(2.0), st.dev, st.meta, sequential{}, ro);
    const auto r = reconstruct(s, st.dev); // +-150 m/s
    CHECK(r.counts[std::size_t(pixel_reason::ambiguous)] > 0.5 * 80 * 60);
    const auto mask = mask_of(
        s.truth, [](int) { return true; }, 1);
    const auto a = accuracy_on(r, s.truth, mask);
    CHECK(a.max_velocity_error < 1e-3); // what is not flagged is right
}

TEST_CASE("the airsoft pellet at 99 m/s (simultaneous subframes) within 0.5 %") {
    for (plan_kind plan : {plan_kind::three, plan_kind::quadrature}) {
        CAPTURE(plan_name(plan));
        auto st = make_setup("dual_sensor", plan, true, 160, 120, 140.0);
        st.meta.registration = affine2{}; // identity
        render_options ro;
        ro.noise = false;
        ro.supersampling = 3;
        const auto s = render(make_scene("pellet"), st.dev, st.meta, dual_sensor{}, ro);
        const auto r = reconstruct(s, st.dev);
        // the pellet flies along the ray of pixel (80, 60): its radial speed there is 99 m/s
        const std::size_t centre = 60 * 160 + 80;
        const auto centre_ray = render_truth(make_scene("pellet"), st.dev, st.meta, 0.0, 1);
        CHECK(centre_ray.velocity_mps[centre] == doctest::Approx(99.0).epsilon(1e-6));
        REQUIRE(std::isfinite(s.truth.velocity_mps[centre]));
        REQUIRE(r.reason[centre] == pixel_reason::ok);
        CHECK(r.velocity_mps[centre] == doctest::Approx(99.0).epsilon(0.005));
        CHECK(r.depth_m[centre] == doctest::Approx(0.397).epsilon(0.005)); // 0.4 m less the radius
        int pellet_pixels = 0;
        for (std::size_t i = 0; i < r.reason.size(); ++i)
            if (std::isfinite(s.truth.velocity_mps[i]) && s.truth.velocity_mps[i] > 50 &&
                r.reason[i] == pixel_reason::ok) {
                ++pellet_pixels;
                CHECK(r.velocity_mps[i] == doctest::Approx(s.truth.velocity_mps[i]).epsilon(0.005));
            }
        CHECK(pellet_pixels >= 1);
    }
}

TEST_CASE("the fan: radial speed grows with the radius and matches its analytic profile") {
    const scene sc = make_scene("fan");
    const fan& f = std::get<fan>(sc.objects[0].shape);
    REQUIRE(f.centre.x == 0.0);
    REQUIRE(f.centre.y == 0.0);
    for (const std::string layout : {"dual_sensor", "sequential"}) {
        CAPTURE(layout);
        auto st = make_setup(layout, plan_kind::quadrature, true, 160, 120, 140.0);
        if (layout == "dual_sensor") st.meta.registration = affine2{};
        render_options ro;
        ro.noise = false;
        const auto s = render(sc, st.dev, st.meta, layout_of(st.meta), ro);
        const auto r = reconstruct(s, st.dev);
        const auto blades = mask_of(
            s.truth, [&](int i) { return s.truth.depth_m[std::size_t(i)] < 1.0f; }, 2);
        // On the optical axis a pixel's ray keeps its polar angle theta; with
        // xi = |(u - c_x, v - c_y)| / F the ray meets the blade where
        //     Z = z_c + (p / 2 pi + slope xi Z) (phi - w/2)
        //  => Z = (z_c + p phic / 2 pi) / (1 - slope xi phic),  phic = phi - w/2,
        // phi grows at omega, and the range is Z sqrt(1 + xi^2).
        double sum_r = 0, sum_v = 0, sum_rr = 0, sum_rv = 0;
        int n = 0;
        for (int y = 0; y < 120; ++y)
            for (int x = 0; x < 160; ++x) {
                const std::size_t i = std::size_t(y * 160 + x);
                if (!blades[i] || r.reason[i] != pixel_reason::ok) continue;
                const double X = (x - 79.5) / 140.0, Y = (y - 59.5) / 140.0, xi = std::hypot(X, Y);
                const double theta = std::atan2(Y, X);
                const double spacing = two_pi / f.blades;
                double phi = std::fmod(f.phase_rad - theta, spacing);
                if (phi < 0) phi += spacing;
                if (phi >= f.blade_width_rad) continue; // between the blades
                const double phic = phi - 0.5 * f.blade_width_rad;
                const double a = f.pitch_m / two_pi, b = f.slope * xi;
                const double denom = 1.0 - b * phic;
                const double Z = (f.centre.z + a * phic) / denom;
                if (Z * xi <= f.hub_radius_m || Z * xi >= f.tip_radius_m)
                    continue; // hub, or beyond the tips
                const double dZ_dphi = (a * denom + b * (f.centre.z + a * phic)) / (denom * denom);
                const double omega = two_pi * f.rpm / 60.0;
                const double v_analytic = -std::sqrt(1.0 + xi * xi) * dZ_dphi * omega;
                CHECK(std::fabs(r.velocity_mps[i] - v_analytic) < 1e-3);
                const double rho = Z * xi;
                sum_r += rho;
                sum_v += r.velocity_mps[i];
                sum_rr += rho * rho;
                sum_rv += rho * r.velocity_mps[i];
                ++n;
            }
        REQUIRE(n > 300);
        const double slope = (n * sum_rv - sum_r * sum_v) / (n * sum_rr - sum_r * sum_r);
        // v ~ -slope_blade * rho * omega (about 39 m/s per metre of radius), a
        // little more off-axis where the ray meets the blade obliquely
        CHECK(slope == doctest::Approx(-f.slope * two_pi * f.rpm / 60.0).epsilon(0.1));
    }
}

TEST_CASE(
    "harmonic-rich modulation: auto fits the known harmonics, the closed form's depth wiggles") {
    auto st = make_setup("dual_sensor", plan_kind::quadrature, true);
    st.meta.registration = affine2{};
    const auto sq = to_series(square_wave<5>());
    st.meta.illumination_harmonics = sq.coefficients;
    st.meta.sensor_harmonics = sq.coefficients;
    render_options ro;
    ro.noise = false;
    const auto s = render(tilted_target(2.0), st.dev, st.meta, dual_sensor{}, ro);
    const auto mask = mask_of(
        s.truth, [&](int i) { return s.truth.depth_m[std::size_t(i)] < 2.0f; }, 1);
    const auto fitted = reconstruct(s, st.dev);
    CHECK(fitted.used == estimator_kind::fit);
    const auto a = accuracy_on(fitted, s.truth, mask);
    CHECK(a.valid >= 0.95 * a.target);
    CHECK(a.max_velocity_error < 1e-3);
    CHECK(a.max_depth_error < 1e-4);
    reconstruct_options o;
    o.estimator = estimator_kind::quadrature;
    const auto closed = reconstruct(s, st.dev, o);
    CHECK_FALSE(closed.warnings.empty());
    CHECK(accuracy_on(closed, s.truth, mask).max_depth_error > 1e-3);
}

TEST_CASE("saturated buckets and dark pixels are marked, not estimated") {
    auto st = make_setup("dual_sensor", plan_kind::quadrature, true);
    st.meta.registration = affine2{};
    scene sc;
    plate close;
    close.path = trajectory::fixed({-0.05, 0.0, 0.25}); // 16 x the light of 1 m, columns 0 to 28
    close.half_width_m = 0.03;
    close.half_height_m = 0.3;
    close.albedo = albedo_pattern::plain(0.9);
    plate dark = wall_at(2.0, albedo_pattern::plain(1e-4));
    sc.add("close", close).add("wall", dark);
    render_options ro;
    ro.seed = 3;
    const auto s = render(sc, st.dev, st.meta, dual_sensor{}, ro);
    const auto r = reconstruct(s, st.dev);
    CHECK(r.counts[std::size_t(pixel_reason::saturated)] > 200);
    CHECK(r.counts[std::size_t(pixel_reason::low_signal)] > 1000);
    for (std::size_t i = 0; i < r.reason.size(); ++i)
        if (r.reason[i] != pixel_reason::ok) CHECK(std::isnan(r.velocity_mps[i]));
    // the saturated pixels are the close plate's
    const std::size_t on_plate = 30 * 80 + 15;
    CHECK(r.reason[on_plate] == pixel_reason::saturated);
}
