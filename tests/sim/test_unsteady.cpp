// The truth's unsteady pixels: a plate sliding sideways in front of a wall,
// its edges crossing pixel centres between the subframes' starts. Which
// columns an edge crosses is computed here from the plate's trajectory and
// the pinhole alone (no ray tracing), and compared with the renderer's mask.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dtof/layout/registry.hpp"
#include "dtof/sim/sim.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

constexpr double plate_z = 1.0, wall_z = 2.0, half_width = 0.08, speed = 2.0, start_x = -0.01;

scene sliding_plate() {
    scene sc;
    plate p;
    p.path = trajectory::uniform({start_x, 0.0, plate_z}, {speed, 0.0, 0.0});
    p.half_width_m = half_width;
    sc.add("plate", p);
    sc.add("wall", wall_at(wall_z));
    return sc;
}

struct setup {
    device dev;
    capture_meta meta;
};

setup make_setup(double reference_time) {
    auto p = pmd19k();
    p.camera.width = 80;
    p.camera.height = 4;
    p.camera.intrinsics = {140.0, 39.5, 1.5};
    meta_request r;
    r.plan = make_plan(p.frequency_hz, p.exposure_s);
    r.subframes = plan_kind::three;
    r.layout = "sequential";
    r.width = p.camera.width;
    r.height = p.camera.height;
    r.timing.spacing_s = 5e-3;
    r.timing.reference_time_s = reference_time;
    r.camera = p.camera.intrinsics;
    return {{p.camera, p.sensor, p.light}, make_meta(r)};
}

/// Whether the centre ray of column x meets the plate at time t: the ray
/// reaches z = plate_z at X = (x - cx) / f plate_z (the pinhole), inside the
/// plate where |X - centre(t)| <= half_width.
bool on_plate(const pinhole& k, int x, double t) {
    const double X = (x - k.cx) / k.focal_px * plate_z;
    return std::fabs(X - (start_x + speed * t)) <= half_width;
}

} // namespace

TEST_CASE("truth: the pixels an edge crosses during the capture are unsteady, and only those") {
    for (const double ref : {0.0, 5e-3}) {
        CAPTURE(ref);
        const setup s = make_setup(ref);
        const scene sc = sliding_plate();
        std::vector<double> starts;
        for (const auto& sf : s.meta.subframes)
            starts.push_back(sf.start_s);
        REQUIRE(starts.size() == 3);
        const ground_truth g = render_truth(sc, s.dev, s.meta, s.meta.reference_time_s, 1, starts);
        REQUIRE(g.unsteady.same_size(80, 4));
        REQUIRE(g.objects == std::vector<std::string>{"plate", "wall"});
        const pinhole& k = s.dev.camera.intrinsics;
        int unsteady_columns = 0;
        for (int x = 0; x < 80; ++x) {
            const bool at_ref = on_plate(k, x, s.meta.reference_time_s);
            bool crossed = false;
            for (double t : starts)
                crossed = crossed || on_plate(k, x, t) != at_ref;
            unsteady_columns += crossed;
            for (int y = 0; y < 4; ++y) {
                CAPTURE(x);
                CHECK((g.unsteady(x, y) != 0) == crossed);
                // The object seen at the reference time: 1 the plate, 2 the wall.
                CHECK(g.object(x, y) == (at_ref ? 1 : 2));
                // The truth is the surface seen at the reference time, steady or not.
                REQUIRE(std::isfinite(g.depth_m(x, y)));
                const double z = at_ref ? plate_z : wall_z;
                const vec3 n = s.dev.camera.ray(x, y);
                CHECK(g.depth_m(x, y) == doctest::Approx(z / n.z).epsilon(1e-6));
            }
        }
        // Each edge moves speed x 10 ms = 2 cm = 2.8 px at 140 px / m: about
        // three columns per edge, two edges.
        CHECK(unsteady_columns >= 4);
        CHECK(unsteady_columns <= 8);
        // Without the subframes' starts nothing is marked, the maps are the same.
        const ground_truth plain = render_truth(sc, s.dev, s.meta, s.meta.reference_time_s, 1);
        CHECK(plain.unsteady.empty());
        CHECK(plain.depth_m.pixels == g.depth_m.pixels);
    }
}

TEST_CASE("truth: a rendered capture's truth carries the unsteady pixels of its subframes") {
    const setup s = make_setup(0.0);
    render_options o;
    o.noise = false;
    const auto layout = layout_registry::global().make("sequential");
    const simulation sim = render(sliding_plate(), s.dev, s.meta, layout, o);
    std::size_t marked = 0;
    for (auto u : sim.truth.unsteady.pixels)
        marked += u;
    CHECK(marked > 0);
    for (int x = 0; x < 80; ++x) {
        bool crossed = false;
        for (const auto& sf : s.meta.subframes)
            crossed = crossed || on_plate(s.dev.camera.intrinsics, x, sf.start_s) !=
                                     on_plate(s.dev.camera.intrinsics, x, 0.0);
        CHECK((sim.truth.unsteady(x, 0) != 0) == crossed);
    }
}
