// Simulated sequences: frame n is the capture taken n / fps later, so the
// scene has moved on. A 3-frame sequence of the sideways plate (1.5 m/s
// along +x) is written and read back as a sequence folder; the plate's edges
// in each frame's truth, lifted to 3D through the camera, sit where the
// plate's speed times the frame interval puts them. Frame 0 is the single
// capture of the same seed; each frame has noise of its own.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "../io/temp_dir.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/io/sequence.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/sim/sequence.hpp"
#include "dtof/sim/sim.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

struct setup {
    scene sc;
    device dev;
    capture_meta meta;
};

setup sideways_plate() {
    const auto p = pmd19k(); // 160 x 120
    meta_request r;
    r.plan = make_plan(p.frequency_hz, p.exposure_s);
    r.subframes = plan_kind::three;
    r.layout = "sequential";
    r.width = p.camera.width;
    r.height = p.camera.height;
    r.timing.spacing_s = p.subframe_spacing_s;
    r.camera = p.camera.intrinsics;
    return {make_scene("target_sideways"), {p.camera, p.sensor, p.light}, make_meta(r)};
}

/// The mean 3D x [m] of the plate's left and right edges over the central
/// rows (within 12 pixels of the optical axis: the plate's image is a
/// trapezoid, whose far side is at least 140 x 0.15 / 1.3 = 16 pixels
/// high): each row's outermost pixels nearer than the wall (3 m), lifted
/// along their rays by the truth's range.
struct edges {
    double left = 0, right = 0;
    int rows = 0;
};

edges plate_edges(const io::capture_truth& t, const pinhole& k) {
    edges e;
    for (int y = 0; y < t.height(); ++y) {
        if (std::fabs(y - k.cy) > 12.0) continue;
        int first = -1, last = -1;
        for (int x = 0; x < t.width(); ++x) {
            const float d = t.depth_m(x, y);
            if (std::isfinite(d) && d < 2.5f) {
                if (first < 0) first = x;
                last = x;
            }
        }
        if (first < 0) continue;
        auto x3 = [&](int x) {
            const double u = x - k.cx, v = y - k.cy, f = k.focal_px;
            return t.depth_m(x, y) * u / std::sqrt(u * u + v * v + f * f);
        };
        e.left += x3(first);
        e.right += x3(last);
        ++e.rows;
    }
    e.left /= e.rows;
    e.right /= e.rows;
    return e;
}

} // namespace

TEST_CASE("shifted_meta moves every time of a capture; frame seeds are distinct and frame 0's "
          "is the run's") {
    const auto s = sideways_plate();
    const auto m = shifted_meta(s.meta, 0.25);
    REQUIRE(m.subframes.size() == s.meta.subframes.size());
    for (std::size_t j = 0; j < m.subframes.size(); ++j) {
        CHECK(m.subframes[j].start_s == s.meta.subframes[j].start_s + 0.25);
        CHECK(m.subframes[j].sensor_frequency_hz == s.meta.subframes[j].sensor_frequency_hz);
        CHECK(m.subframes[j].phase_rad == s.meta.subframes[j].phase_rad);
    }
    CHECK(m.reference_time_s == s.meta.reference_time_s + 0.25);
    CHECK(frame_seed(7, 0) == 7);
    std::set<std::uint64_t> seeds;
    for (std::uint64_t seed : {1u, 2u, 3u})
        for (std::size_t n = 0; n < 50; ++n)
            seeds.insert(frame_seed(seed, n));
    CHECK(seeds.size() == 150); // seed + n would repeat: (1, 1) and (2, 0)
    CHECK_THROWS_AS(sequence_info_of({0, 30.0}), domain_error);
    CHECK_THROWS_AS(sequence_info_of({3, 0.0}), domain_error);
}

TEST_CASE("a 3-frame sequence of the sideways plate: each frame's truth is the plate moved by "
          "its speed times the frame interval") {
    const auto s = sideways_plate();
    const any_layout layout = layout_of(s.meta);
    render_options o;
    o.noise = false;
    const double fps = 15.0, speed = 1.5; // make_scene("target_sideways"): 1.5 m/s along +x
    dtof_test::temp_dir tmp;
    const auto dir = tmp / "seq";
    write_simulated_sequence(dir, s.sc, s.dev, s.meta, layout, o, {3, fps});

    const auto info = io::read_sequence_info(dir);
    REQUIRE(info.size() == 3);
    CHECK(info.frames_per_second == fps);
    std::vector<edges> e;
    for (std::size_t n = 0; n < 3; ++n) {
        CAPTURE(n);
        const double dt = static_cast<double>(n) / fps;
        CHECK(info.frames[n].start_s == doctest::Approx(dt).epsilon(1e-15));
        const auto m = io::read_capture_meta(dir / info.frames[n].folder);
        CHECK(m.reference_time_s == doctest::Approx(s.meta.reference_time_s + dt).epsilon(1e-14));
        for (std::size_t j = 0; j < m.subframes.size(); ++j)
            CHECK(m.subframes[j].start_s ==
                  doctest::Approx(s.meta.subframes[j].start_s + dt).epsilon(1e-14));
        const auto truth = io::read_capture_truth(dir / info.frames[n].folder);
        REQUIRE(truth);
        e.push_back(plate_edges(*truth, s.dev.camera.intrinsics));
        REQUIRE(e.back().rows == 24);
    }
    // The plate is 0.4 m wide turned 30 degrees about the vertical: its edges
    // are 0.2 cos(30) m either side of its centre in x, the centre at x =
    // -0.05 m at t = 0 (make_scene). The truth is NaN where a pixel's ray
    // does not stay on the plate from the reference time to the last
    // subframe's start: the trailing (left) edge shows where the plate still
    // is then, speed x that time further right; the leading edge is the
    // plate's at the reference time.
    const double half_x = 0.2 * std::cos(30.0 * 3.14159265358979 / 180.0);
    double last_start = 0.0;
    for (const auto& sf : s.meta.subframes)
        last_start = std::max(last_start, sf.start_s - s.meta.reference_time_s);
    REQUIRE(last_start > 0.0);
    const double pixel_m = 1.2 / s.dev.camera.intrinsics.focal_px; // one pixel at 1.2 m
    for (std::size_t n = 0; n < 3; ++n) {
        CAPTURE(n);
        const double centre = -0.05 + speed * static_cast<double>(n) / fps; // 0.1 m a frame
        CHECK(std::fabs(e[n].right - (centre + half_x)) < 1.5 * pixel_m);
        CHECK(std::fabs(e[n].left - (centre - half_x + speed * last_start)) < 1.5 * pixel_m);
        // and from frame to frame, the displacement alone
        CHECK(std::fabs(e[n].right - e[0].right - speed * static_cast<double>(n) / fps) <
              1.5 * pixel_m);
    }
}

TEST_CASE("frame 0 is the single capture of the run's seed; later frames have noise of their "
          "own, from their frame seed") {
    const auto s = sideways_plate();
    const any_layout layout = layout_of(s.meta);
    render_options o;
    o.seed = 5;
    const sequence_request r{2, 30.0};
    const auto single = render(s.sc, s.dev, s.meta, layout, o);
    const auto f0 = render_sequence_frame(s.sc, s.dev, s.meta, layout, o, r, 0);
    const auto f1 = render_sequence_frame(s.sc, s.dev, s.meta, layout, o, r, 1);
    CHECK(f0.cap.raw.pixels == single.cap.raw.pixels);
    render_options same_seed = o;
    const auto later_same_noise =
        render(s.sc, s.dev, shifted_meta(s.meta, 1.0 / 30.0), layout, same_seed);
    CHECK_FALSE(f1.cap.raw.pixels == later_same_noise.cap.raw.pixels);
    render_options own = o;
    own.seed = frame_seed(5, 1);
    CHECK(f1.cap.raw.pixels ==
          render(s.sc, s.dev, shifted_meta(s.meta, 1.0 / 30.0), layout, own).cap.raw.pixels);
}
