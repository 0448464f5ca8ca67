// A sensor layout written outside the library, through its public extension
// points only (the sensor_layout concept and the registry): a sensor read out
// right to left, so every plane holds its subframe mirrored. The simulator
// renders through it, dtof::reconstruct finds it by meta.json's "layout" in
// the registry, and the maps must equal those of the same scene captured
// sequentially pixel for pixel (the mirror moves samples, it changes none),
// and the truth within the noise-free closed form's accuracy.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "dtof/layout/layout.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "dtof/sim/sim.hpp"

namespace {

struct mirrored {
    static constexpr std::string_view name = "toy_mirrored";

    int subframe_at(const dtof::capture_meta& m, int plane, int, int) const {
        for (std::size_t j = 0; j < m.subframes.size(); ++j)
            if (m.subframes[j].plane == plane) return int(j);
        return -1;
    }
    std::array<double, 2> scene_position(const dtof::capture_meta& m, int, int x, int y) const {
        return {double(m.width - 1 - x), double(y)};
    }
    void validate(const dtof::capture_meta& m, int plane_count) const {
        for (std::size_t j = 0; j < m.subframes.size(); ++j)
            if (m.subframes[j].plane < 0 || m.subframes[j].plane >= plane_count)
                throw dtof::layout_error("toy_mirrored: subframe " + std::to_string(j) +
                                         " reads plane " + std::to_string(m.subframes[j].plane) +
                                         " of " + std::to_string(plane_count));
    }
    void demultiplex(const dtof::capture_meta& m, const dtof::raw_planes& raw, int subframe,
                     dtof::image_view<float> out, dtof::image_view<std::uint8_t> valid) const {
        validate(m, raw.planes);
        dtof::require_size(out, m.width, m.height, "toy_mirrored output");
        dtof::require_size(valid, m.width, m.height, "toy_mirrored mask");
        const auto in = raw.view(m.subframes.at(std::size_t(subframe)).plane);
        for (int y = 0; y < m.height; ++y)
            for (int x = 0; x < m.width; ++x) {
                const float v = in(m.width - 1 - x, y);
                out(x, y) = v;
                valid(x, y) = std::isfinite(v) ? 1 : 0;
            }
    }
};
static_assert(dtof::sensor_layout<mirrored>);

} // namespace

TEST_CASE("a layout written outside the library runs through the simulator and dtof::reconstruct") {
    using namespace dtof::sim;
    constexpr int W = 40, H = 30;
    auto p = pmd19k();
    p.camera.width = W;
    p.camera.height = H;
    // principal point off centre: the image is not left-right symmetric
    p.camera.intrinsics = {36.0, (W - 1) / 2.0 + 9.0, (H - 1) / 2.0};
    meta_request r;
    r.plan = dtof::make_plan(p.frequency_hz, p.exposure_s);
    r.subframes = plan_kind::quadrature;
    r.layout = "sequential";
    r.width = W;
    r.height = H;
    r.camera = p.camera.intrinsics;
    r.timing.simultaneous =
        true; // the closed forms are exact: the maps can be compared bit for bit
    const dtof::capture_meta sequential_meta = make_meta(r);
    dtof::capture_meta toy_meta = sequential_meta;
    toy_meta.layout = std::string(mirrored::name);

    dtof::layout_registry::global().add<mirrored>(mirrored{}, true);
    const device dev{p.camera, p.sensor, p.light};
    const scene sc = make_scene("target");
    render_options exact;
    exact.noise = false;
    const auto seq = render(sc, dev, sequential_meta, dtof::sequential{}, exact);
    const auto toy = render(sc, dev, toy_meta, mirrored{}, exact);
    // the raw planes really are mirrored (the test would prove nothing otherwise)
    std::size_t mirrored_samples = 0, moved_samples = 0;
    for (int plane = 0; plane < seq.cap.raw.planes; ++plane)
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                mirrored_samples +=
                    toy.cap.raw.view(plane)(x, y) == seq.cap.raw.view(plane)(W - 1 - x, y);
                moved_samples += toy.cap.raw.view(plane)(x, y) != seq.cap.raw.view(plane)(x, y);
            }
    CHECK(mirrored_samples == seq.cap.raw.pixels.size());
    CHECK(moved_samples > seq.cap.raw.pixels.size() / 4);

    const dtof::reconstruction a = dtof::reconstruct(seq.cap);
    const dtof::reconstruction b = dtof::reconstruct(toy.cap);
    CHECK(b.used == dtof::estimator_kind::quadrature);
    CHECK(b.used == a.used);
    CHECK(b.counts == a.counts);
    std::size_t compared = 0, equal = 0, near_truth = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (a.reason(x, y) != dtof::pixel_reason::ok) continue;
            ++compared;
            if (b.reason(x, y) == dtof::pixel_reason::ok &&
                b.velocity_mps(x, y) == a.velocity_mps(x, y) && b.depth_m(x, y) == a.depth_m(x, y))
                ++equal;
            const float tv = seq.truth.velocity_mps(x, y), td = seq.truth.depth_m(x, y);
            if (std::isfinite(tv) && std::fabs(b.velocity_mps(x, y) - tv) < 1e-3 &&
                std::fabs(b.depth_m(x, y) - td) < 1e-4)
                ++near_truth;
        }
    MESSAGE("toy layout: " << moved_samples << " of " << seq.cap.raw.pixels.size()
                           << " raw samples moved; " << compared << " valid pixels, " << equal
                           << " equal to sequential, " << near_truth
                           << " within 1e-3 m/s and 0.1 mm of the truth");
    CHECK(compared > std::size_t(W) * H * 9 / 10);
    CHECK(equal == compared);
    CHECK(near_truth == compared);
}

namespace {

/// The sequential layout without its optional members: every plane is
/// copied by demultiplex, flags go through the 0/1 numbers path.
struct copying_sequential {
    static constexpr std::string_view name = "toy_copying_sequential";
    dtof::sequential base;
    int subframe_at(const dtof::capture_meta& m, int p, int x, int y) const {
        return base.subframe_at(m, p, x, y);
    }
    std::array<double, 2> scene_position(const dtof::capture_meta& m, int s, int x, int y) const {
        return base.scene_position(m, s, x, y);
    }
    void validate(const dtof::capture_meta& m, int n) const { base.validate(m, n); }
    void demultiplex(const dtof::capture_meta& m, const dtof::raw_planes& raw, int s,
                     dtof::image_view<float> out, dtof::image_view<std::uint8_t> valid) const {
        base.demultiplex(m, raw, s, out, valid);
    }
};
static_assert(dtof::sensor_layout<copying_sequential>);

} // namespace

TEST_CASE("planes read in place and saturation flags as flags give the copying path's maps") {
    using namespace dtof::sim;
    constexpr int W = 32, H = 24;
    auto p = pmd19k();
    p.camera.width = W;
    p.camera.height = H;
    p.camera.intrinsics = {30.0, (W - 1) / 2.0, (H - 1) / 2.0};
    meta_request r;
    r.plan = dtof::make_plan(p.frequency_hz, p.exposure_s);
    r.subframes = plan_kind::quadrature;
    r.width = W;
    r.height = H;
    r.camera = p.camera.intrinsics;
    const dtof::capture_meta meta = make_meta(r);
    const device dev{p.camera, p.sensor, p.light};
    render_options noisy;
    noisy.seed = 3;
    auto sim = render(make_scene("target"), dev, meta, dtof::sequential{}, noisy);
    // what a camera gives: non-finite samples and buckets at the full well
    sim.cap.raw.view(1)(5, 7) = std::numeric_limits<float>::infinity();
    sim.cap.raw.view(2)(9, 3) = std::numeric_limits<float>::quiet_NaN();
    REQUIRE(sim.cap.meta.full_well_e);
    for (int x = 12; x < 15; ++x)
        sim.cap.intensity.view(3)(x, 10) = static_cast<float>(2.0 * *sim.cap.meta.full_well_e);
    dtof::capture copied = sim.cap;
    copied.meta.layout = std::string(copying_sequential::name);
    dtof::layout_registry::global().add<copying_sequential>(copying_sequential{}, true);
    CHECK(dtof::layout_of(sim.cap.meta).identity_plane(sim.cap.meta, 1) == 1);
    CHECK(dtof::layout_of(copied.meta).identity_plane(copied.meta, 1) == -1);

    for (bool align : {false, true}) {
        CAPTURE(align);
        dtof::reconstruct_options o;
        o.align = align;
        const auto a = dtof::reconstruct(sim.cap, o);
        const auto b = dtof::reconstruct(copied, o);
        CHECK(a.counts == b.counts);
        CHECK(a.counts[std::size_t(dtof::pixel_reason::saturated)] >= 3);
        CHECK(a.reason(5, 7) == dtof::pixel_reason::no_data);
        CHECK(a.reason(9, 3) == dtof::pixel_reason::no_data);
        CHECK(a.reason(13, 10) == dtof::pixel_reason::saturated);
        std::size_t same = 0, compared = 0;
        for (std::size_t i = 0; i < a.velocity_mps.pixels.size(); ++i) {
            if (a.reason[i] != dtof::pixel_reason::ok) continue;
            ++compared;
            same += a.velocity_mps.pixels[i] == b.velocity_mps.pixels[i] &&
                    a.depth_m.pixels[i] == b.depth_m.pixels[i] &&
                    a.velocity_sigma_mps.pixels[i] == b.velocity_sigma_mps.pixels[i];
        }
        CHECK(compared > std::size_t(W) * H / 2);
        CHECK(same == compared);
    }
}
