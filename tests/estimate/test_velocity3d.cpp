#include <doctest/doctest.h>

#include <cmath>
#include <dtof/estimate/velocity3d.hpp>

using namespace dtof;

namespace {
// Independent forward: project a moving point at two nearby times.
struct obs {
    double u, v, distance, radial, fu, fv;
};
obs observe(const pinhole& cam, const double P[3], const double V[3]) {
    auto project = [&](double t, double& u, double& v) {
        const double X = P[0] + V[0] * t, Y = P[1] + V[1] * t, Z = P[2] + V[2] * t;
        u = cam.cx + cam.focal_px * X / Z;
        v = cam.cy + cam.focal_px * Y / Z;
    };
    const double h = 1e-6;
    double u0, v0, u1, v1, um, vm;
    project(0.0, u0, v0);
    project(h, u1, v1);
    project(-h, um, vm);
    const double r = std::sqrt(P[0] * P[0] + P[1] * P[1] + P[2] * P[2]);
    const double radial = -(P[0] * V[0] + P[1] * V[1] + P[2] * V[2]) / r; // towards the camera positive
    return {u0, v0, r, radial, (u1 - um) / (2 * h), (v1 - vm) / (2 * h)};
}
} // namespace

TEST_CASE("3D velocity from radial speed, depth and flow is exact off-axis; the paper's form is not") {
    const pinhole cam{140.0, 79.5, 59.5};
    const double cases[][6] = {{0.0, 0.0, 2.0, 0.3, -0.2, 1.5},
                               {0.6, -0.4, 1.5, -2.0, 0.5, -3.0},
                               {-0.9, 0.7, 2.2, 1.0, 1.0, 4.0}};
    for (const auto& c : cases) {
        const double P[3] = {c[0], c[1], c[2]}, V[3] = {c[3], c[4], c[5]};
        const obs o = observe(cam, P, V);
        const velocity3 w = velocity_field(cam, o.u, o.v, o.distance, o.radial, o.fu, o.fv);
        CHECK(w.x == doctest::Approx(V[0]).epsilon(1e-6));
        CHECK(w.y == doctest::Approx(V[1]).epsilon(1e-6));
        CHECK(w.z == doctest::Approx(V[2]).epsilon(1e-6));
        const velocity3 p = paper_velocity_field(cam, o.u, o.v, o.distance, o.radial, o.fu, o.fv);
        if (c[0] != 0.0) CHECK(std::fabs(p.x - V[0]) > 1e-3);
    }
    CHECK_THROWS_AS(velocity_field(pinhole{0, 0, 0}, 0, 0, 1, 0, 0, 0), domain_error);
}
