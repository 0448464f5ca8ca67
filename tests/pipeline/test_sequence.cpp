// A sequence reconstructed in one call: every frame with the same options,
// its start time and the rate kept beside it. A plate approaching at 2 m/s
// is rendered noise-free 3 times, 0.05 s apart, each frame's subframes
// exposed together: every frame's velocity is the plate's 2 m/s towards the
// camera seen along each pixel's ray, and its depth is nearer by 0.1 m a
// frame, as the speed says.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "dtof/layout/registry.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "dtof/pipeline/sequence.hpp"
#include "dtof/sim/sim.hpp"

using namespace dtof;

namespace {

double median(std::vector<double> v) {
    REQUIRE(!v.empty());
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

} // namespace

TEST_CASE("reconstruct_sequence: every frame against what the plate's motion gives") {
    const auto p = sim::pmd19k(); // 160 x 120
    sim::meta_request req;
    req.plan = make_plan(p.frequency_hz, p.exposure_s);
    req.width = p.camera.width;
    req.height = p.camera.height;
    req.timing.simultaneous = true; // every subframe of a frame exposed at once
    req.camera = p.camera.intrinsics;
    const capture_meta meta = sim::make_meta(req);
    const sim::device dev{p.camera, p.sensor, p.light};
    sim::scene sc; // the plate of make_scene("target"), plain and without the wall
    sim::plate plate;
    plate.path = sim::trajectory::uniform({0.0, 0.0, 1.2}, {0.0, 0.0, -2.0});
    plate.albedo = sim::albedo_pattern::plain(0.6);
    sc.add("plate", plate);
    const any_layout layout = layout_of(meta);
    const double fps = 20.0;
    std::vector<capture> frames;
    std::vector<double> starts;
    for (int n = 0; n < 3; ++n) {
        sim::render_options o;
        o.noise = false;
        o.supersampling = 1;
        const double t = n / fps;
        capture_meta m = meta;
        for (auto& s : m.subframes)
            s.start_s += t;
        m.reference_time_s += t;
        frames.push_back(sim::render(sc, dev, m, layout, o).cap);
        starts.push_back(t);
    }
    reconstruct_options options;
    options.threads = 2;
    std::vector<double> progress;
    options.progress = [&](double f) { progress.push_back(f); };
    const auto r = reconstruct_sequence(frames, starts, fps, options);
    REQUIRE(r.size() == 3);
    CHECK(r.start_s == starts);
    CHECK(r.frames_per_second == fps);
    CHECK(std::is_sorted(progress.begin(), progress.end()));
    CHECK(progress.back() == 1.0);

    const auto& k = p.camera.intrinsics;
    for (std::size_t n = 0; n < 3; ++n) {
        CAPTURE(n);
        const auto& f = r.frames[n];
        // The infinite plate z = 1.2 - 2 t fills the view: along the unit ray
        // n, range s = z / n_z, so ds/dt = -2 / n_z: 2 / n_z towards the camera.
        const double z = 1.2 - 2.0 * starts[n];
        std::vector<double> dv, dd;
        for (int y = 0; y < f.height(); ++y)
            for (int x = 0; x < f.width(); ++x) {
                if (!std::isfinite(f.velocity_mps(x, y))) continue;
                const double u = x - k.cx, v = y - k.cy;
                const double nz = k.focal_px / std::sqrt(u * u + v * v + k.focal_px * k.focal_px);
                dv.push_back(std::fabs(f.velocity_mps(x, y) - 2.0 / nz));
                dd.push_back(std::fabs(f.depth_m(x, y) - z / nz));
            }
        CHECK(dv.size() > f.pixels() * 9 / 10);
        CHECK(median(dv) < 0.02);
        CHECK(median(dd) < 0.005);
        // the same options on every frame: what reconstruct gives on its own
        reconstruct_options alone = options;
        alone.progress = {};
        const auto single = reconstruct(frames[n], alone);
        REQUIRE(single.velocity_mps.pixels.size() == f.velocity_mps.pixels.size());
        CHECK(std::memcmp(single.velocity_mps.pixels.data(), f.velocity_mps.pixels.data(),
                          f.velocity_mps.pixels.size() * sizeof(float)) == 0);
        CHECK(single.used == f.used);
    }
}

TEST_CASE("reconstruct_sequence refuses inconsistent inputs") {
    std::vector<capture> none;
    const std::vector<double> t0{};
    CHECK_THROWS_AS(reconstruct_sequence(none, t0, 10.0), domain_error);
    std::vector<capture> two(2);
    const std::vector<double> one{0.0};
    CHECK_THROWS_WITH_AS(reconstruct_sequence(two, one, 10.0),
                         doctest::Contains("1 start times for 2 frames"), domain_error);
    const std::vector<double> same{0.5, 0.5};
    CHECK_THROWS_WITH_AS(reconstruct_sequence(two, same, 10.0),
                         doctest::Contains("frame 1 does not start after frame 0"), domain_error);
    const std::vector<double> fine{0.0, 0.1};
    CHECK_THROWS_AS(reconstruct_sequence(two, fine, 0.0), domain_error);
}
