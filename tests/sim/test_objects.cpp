// Scene geometry against independent computation: each object's range along
// a ray is found again by bisection on the object's implicit surface, and the
// range rate by a central difference of that range in time.
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <optional>

#include "dtof/sim/objects.hpp"
#include "dtof/sim/scene.hpp"

using namespace dtof::sim;

namespace {

/// The first s in (lo, hi) where f changes sign (scanned in `steps`, then bisected).
std::optional<double> first_root(const std::function<double(double)>& f, double lo, double hi,
                                 int steps = 20000) {
    double a = lo, fa = f(a);
    for (int i = 1; i <= steps; ++i) {
        const double b = lo + (hi - lo) * i / steps, fb = f(b);
        if ((fa <= 0) != (fb <= 0)) {
            double x0 = a, x1 = b, f0 = fa;
            for (int k = 0; k < 200; ++k) {
                const double m = 0.5 * (x0 + x1), fm = f(m);
                if ((fm <= 0) == (f0 <= 0)) {
                    x0 = m;
                    f0 = fm;
                } else {
                    x1 = m;
                }
            }
            return 0.5 * (x0 + x1);
        }
        a = b;
        fa = fb;
    }
    return std::nullopt;
}

/// Central difference of a range function of time.
double rate_of(const std::function<double(double)>& range_at, double t, double h = 1e-5) {
    return (range_at(t + h) - range_at(t - h)) / (2 * h);
}

template <class Shape>
void check_against(const Shape& shape, const vec3& n, double t,
                   const std::function<double(double, double)>& brute, double tol_s = 1e-9,
                   double tol_rate = 1e-5) {
    const auto hit = shape.intersect(n, t);
    const double s_ref = brute(t, 0.0);
    REQUIRE(hit.has_value());
    CHECK(hit->range_m == doctest::Approx(s_ref).epsilon(tol_s));
    const double rate_ref = rate_of([&](double tt) { return brute(tt, 0.0); }, t);
    CHECK(hit->range_rate_mps == doctest::Approx(rate_ref).epsilon(tol_rate).scale(1.0));
}

} // namespace

TEST_CASE("a fronto-parallel plate: range Z / n_z and rate v_z / n_z (hand values)") {
    plate p;
    p.path = trajectory::uniform({0.0, 0.0, 2.0}, {0.0, 0.0, -3.0});
    p.half_width_m = 1.0;
    p.half_height_m = 1.0;
    const vec3 n = normalized(vec3{0.3, -0.2, 1.0});
    const double nz = n.z;
    const auto h = p.intersect(n, 0.1); // plate at z = 1.7
    REQUIRE(h);
    CHECK(h->range_m == doctest::Approx(1.7 / nz).epsilon(1e-14));
    CHECK(h->range_rate_mps == doctest::Approx(-3.0 / nz).epsilon(1e-14));
    // outside the rectangle: the ray at x = 1.7 * 0.3 / 1 = 0.51 m hits, at 0.7 / 0.3 it misses
    CHECK_FALSE(p.intersect(normalized(vec3{0.9, 0.0, 1.0}), 0.1).has_value());
}

TEST_CASE("a tilted plate sliding sideways has a radial rate; range and rate match bisection") {
    plate p;
    p.path = trajectory::uniform({-0.1, 0.05, 1.2}, {1.5, 0.2, -0.4});
    p.axes = tilted_frame(0.5, -0.3);
    p.half_width_m = 0.5;
    p.half_height_m = 0.4;
    for (const vec3& dir : {vec3{0.0, 0.0, 1.0}, vec3{0.2, 0.1, 1.0}, vec3{-0.15, -0.2, 1.0}}) {
        const vec3 n = normalized(dir);
        check_against(p, n, 0.004, [&](double t, double) {
            const vec3 c = p.path.position(t);
            return *first_root([&](double s) { return dot(p.axes.w, n * s - c); }, 0.01, 5.0);
        });
    }
    const auto h = p.intersect(vec3{0, 0, 1}, 0.0);
    REQUIRE(h);
    CHECK(std::fabs(h->range_rate_mps) > 0.3); // lateral motion of a tilted plate changes the range
}

TEST_CASE("a moving sphere: on-axis hand values, off-axis bisection") {
    sphere b;
    b.radius_m = 0.5;
    b.path = trajectory::uniform({0.0, 0.0, 2.0}, {0.0, 0.0, -3.0});
    const auto h = b.intersect({0, 0, 1}, 0.0);
    REQUIRE(h);
    CHECK(h->range_m == doctest::Approx(1.5).epsilon(1e-14));
    CHECK(h->range_rate_mps == doctest::Approx(-3.0).epsilon(1e-12));

    sphere s2;
    s2.radius_m = 0.2;
    s2.path = trajectory::uniform({0.1, -0.05, 1.5}, {2.0, 1.0, -8.0});
    for (const vec3& dir : {vec3{0.05, -0.03, 1.0}, vec3{0.15, 0.0, 1.0}, vec3{0.0, -0.1, 1.0}}) {
        const vec3 n = normalized(dir);
        check_against(s2, n, 0.002, [&](double t, double) {
            const vec3 c = s2.path.position(t);
            return *first_root([&](double s) { return norm(n * s - c) - s2.radius_m; }, 0.01, 3.0);
        });
    }
    CHECK_FALSE(s2.intersect(normalized(vec3{0.5, 0.5, 1.0}), 0.0).has_value());
}

TEST_CASE(
    "a rotated box on a sinusoidal path: range and rate match bisection on each visible face") {
    box bx;
    bx.path = trajectory::oscillating({0.0, 0.0, 0.8}, {0.01, 0.0, 0.05}, 1.5);
    bx.axes = tilted_frame(0.5, -0.35);
    bx.half_extent_m = {0.04, 0.06, 0.025};
    int faces_seen = 0, last_face = -1;
    for (const vec3& dir : {vec3{0.0, 0.0, 1.0}, vec3{0.05, 0.0, 1.0}, vec3{-0.04, 0.03, 1.0},
                            vec3{0.0, -0.06, 1.0}}) {
        const vec3 n = normalized(dir);
        const double t = 0.13;
        check_against(bx, n, t, [&](double tt, double) {
            const vec3 c = bx.path.position(tt);
            return *first_root(
                [&](double s) {
                    const vec3 l = bx.axes.to_local(n * s - c);
                    return std::max({std::fabs(l.x) / bx.half_extent_m.x,
                                     std::fabs(l.y) / bx.half_extent_m.y,
                                     std::fabs(l.z) / bx.half_extent_m.z}) -
                           1.0;
                },
                0.3, 1.5);
        });
        const auto h = bx.intersect(n, t);
        if (h && h->surface != last_face) {
            ++faces_seen;
            last_face = h->surface;
        }
    }
    CHECK(faces_seen >= 2);
    // the sinusoidal path: velocity 2 pi f A cos(2 pi f t)
    const vec3 v = bx.path.rate(0.0);
    CHECK(v.z == doctest::Approx(dtof::two_pi * 1.5 * 0.05).epsilon(1e-14));
}

TEST_CASE(
    "a fan on the optical axis: the helicoid's axial speed is pitch * rpm / 60 at every radius") {
    fan f;
    f.centre = {0.0, 0.0, 0.6};
    f.pitch_m = 0.12;
    f.slope = 0.0;
    f.rpm = -900.0; // z = z0 + lead (phi - w/2): lead * omega < 0 approaches
    f.blades = 3;
    f.blade_width_rad = 1.2;
    f.hub_radius_m = 0.02;
    f.tip_radius_m = 0.2;
    const double axial = f.pitch_m * f.rpm / 60.0; // dz/dt [m/s]
    int on_blade = 0;
    for (double r : {0.03, 0.08, 0.12, 0.18})
        for (double ang = 0.0; ang < dtof::two_pi; ang += 0.37) {
            // a ray through the point at radius r (at z ~ 0.6) and angle ang
            const vec3 n = normalized(vec3{r * std::cos(ang), r * std::sin(ang), 0.6});
            const auto h = f.intersect(n, 0.01);
            if (!h || h->surface == 0) continue;
            ++on_blade;
            // s = Z / n_z and dZ/dt = axial for a helicoid: ds/dt = axial / n_z
            CHECK(h->range_rate_mps == doctest::Approx(axial / n.z).epsilon(1e-9));
        }
    CHECK(on_blade > 10);
}

TEST_CASE(
    "a fan off the optical axis with blades at a constant angle: range and rate match bisection") {
    fan f;
    f.centre = {0.05, -0.03, 0.7};
    f.pitch_m = 0.02;
    f.slope = -0.3;
    f.rpm = 1500.0;
    f.blades = 4;
    f.blade_width_rad = 0.9;
    const double t = 0.002;
    int checked = 0;
    for (double r : {0.05, 0.1, 0.14})
        for (double ang = 0.1; ang < dtof::two_pi; ang += 0.5) {
            const vec3 p{f.centre.x + r * std::cos(ang), f.centre.y + r * std::sin(ang),
                         f.centre.z};
            const vec3 n = normalized(p);
            const auto h = f.intersect(n, t);
            if (!h || h->surface == 0) continue;
            // G(s) = Z - z_c - lead(rho) (phi - w/2), phi continuous near the hit
            auto range_at = [&](double tt) {
                auto G = [&](double s) {
                    const double X = s * n.x - f.centre.x, Y = s * n.y - f.centre.y;
                    const double rho = std::hypot(X, Y);
                    const double theta = std::atan2(Y, X);
                    double phi = std::remainder(f.phase_rad + f.omega_rad_s() * tt - theta - 0.45,
                                                dtof::two_pi / f.blades) +
                                 0.45;
                    return s * n.z - f.centre.z -
                           (f.pitch_m / dtof::two_pi + f.slope * rho) * (phi - 0.45);
                };
                return *first_root(G, h->range_m - 0.02, h->range_m + 0.02, 2000);
            };
            const double phi = f.angle_behind_edge(
                std::atan2(n.y * h->range_m - f.centre.y, n.x * h->range_m - f.centre.x), t);
            if (phi < 0.05 || phi > 0.85) continue; // keep clear of the blade edges
            ++checked;
            CHECK(h->range_m == doctest::Approx(range_at(t)).epsilon(1e-10));
            CHECK(h->range_rate_mps == doctest::Approx(rate_of(range_at, t, 1e-6)).epsilon(1e-5));
        }
    CHECK(checked >= 5);
}

TEST_CASE("a scene returns the nearest surface and tells objects apart") {
    scene s;
    plate target;
    target.path = trajectory::fixed({0, 0, 1.0});
    target.half_width_m = 0.1;
    target.half_height_m = 0.1;
    s.add("target", target).add("wall", wall_at(3.0));
    const auto a = s.trace({0, 0, 1}, 0.0);
    REQUIRE(a);
    CHECK(a->object == 0);
    CHECK(a->hit.range_m == doctest::Approx(1.0));
    const auto b = s.trace(normalized(vec3{0.5, 0, 1}), 0.0);
    REQUIRE(b);
    CHECK(b->object == 1);
    CHECK(b->hit.range_m == doctest::Approx(3.0 * std::sqrt(1.25)));
    CHECK(a->surface_id() != b->surface_id());
}
