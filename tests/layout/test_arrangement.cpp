// The forward half of a layout (arrangement.hpp): where each layout puts a
// plan's subframes, what the registry refuses at registration, and the
// layouts' flag demultiplexing checked against brute force: a sample
// contributes to an output value exactly when an impulse there moves it.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "../../examples/mosaic2x2.hpp"
#include "dtof/layout/layout.hpp"

using namespace dtof;

namespace {

std::string error_of(auto&& f) {
    try {
        f();
    } catch (const std::exception& e) {
        return e.what();
    }
    return {};
}
bool has(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

/// A capture_meta of n subframes arranged by `layout` on a w x h frame.
capture_meta arranged(const any_layout& layout, int n, int w = 9, int h = 7) {
    capture_meta m;
    m.width = w;
    m.height = h;
    m.exposure_s = 1e-3;
    m.illumination_hz = 3e7;
    m.layout = std::string(layout.name());
    m.subframes.resize(static_cast<std::size_t>(n));
    const arrangement a = layout.arrange(n);
    apply_placements(a, m);
    if (a.sensors() > 1) m.registration = affine2{{1.001, -0.002, 0.40, 0.002, 1.001, -0.30}};
    check_arrangement(layout, m);
    return m;
}

/// A mosaic whose arrangement goes wrong in one chosen way.
struct broken_mosaic : mosaic2x2 {
    enum class fault { none, same_cell, cell_out_of_range, shared_input } how = fault::none;
    static constexpr std::string_view name = "broken_mosaic";
    arrangement arrange(int n) const {
        arrangement a = mosaic2x2::arrange(n);
        if (n >= 2 && how == fault::same_cell) a.subframes[1].layout_params.set("cell", 0.0);
        if (n >= 2 && how == fault::shared_input) a.subframes[1].input = 0;
        return a;
    }
    // validate() of the base accepts a cell 0..3 only; this one also lets 4 through,
    // which subframe_at() never finds: the registry's probe must catch it
    void validate(const capture_meta& m, int planes) const {
        if (how != fault::cell_out_of_range) mosaic2x2::validate(m, planes);
    }
};
struct bad_range_mosaic : broken_mosaic {
    arrangement arrange(int n) const {
        arrangement a = mosaic2x2::arrange(n);
        if (n >= 2) a.subframes[1].layout_params.set("cell", 4.0);
        return a;
    }
};

} // namespace

TEST_CASE("built-in layouts arrange a plan's subframes over planes, pixels, sensors and slots") {
    auto& reg = layout_registry::global();
    const arrangement seq = reg.make("sequential").arrange(3);
    CHECK(seq.planes() == 3);
    CHECK(seq.slots() == 3);
    CHECK(seq.sensors() == 1);
    for (int j = 0; j < 3; ++j) {
        CHECK(seq.subframes[std::size_t(j)].plane == j);
        CHECK(seq.subframes[std::size_t(j)].slot == j);
    }
    const arrangement cb = reg.make("checkerboard").arrange(3);
    CHECK(cb.planes() == 2);
    CHECK(cb.slots() == 2);
    CHECK(cb.inputs() == 2);
    CHECK(cb.subframes[0].pixels == pixel_set::even);
    CHECK(cb.subframes[1].pixels == pixel_set::odd);
    CHECK(cb.subframes[1].slot == 0);
    CHECK(cb.subframes[2].plane == 1);
    const arrangement ds = reg.make("dual_sensor").arrange(4);
    CHECK(ds.sensors() == 2);
    CHECK(ds.slots() == 2);
    CHECK(ds.subframes[3].sensor == 1);
    CHECK(ds.subframes[3].slot == 1);
}

TEST_CASE("a registered mosaic is arranged, validated and probed like a built-in layout") {
    layout_registry reg; // the global one stays as other tests expect it
    reg.add<mosaic2x2>();
    const any_layout mosaic = reg.make("mosaic2x2");
    CHECK(mosaic.arranges());
    const capture_meta m = arranged(mosaic, 4);
    for (int j = 0; j < 4; ++j) {
        CHECK(m.subframes[std::size_t(j)].plane == 0);
        CHECK(*m.subframes[std::size_t(j)].layout_params.number("cell") == j);
        CHECK(mosaic.placement_of(m, j).input == j);
    }
    // cell = 2 (y % 2) + x % 2
    CHECK(mosaic.subframe_at(m, 0, 0, 0) == 0);
    CHECK(mosaic.subframe_at(m, 0, 1, 0) == 1);
    CHECK(mosaic.subframe_at(m, 0, 0, 1) == 2);
    CHECK(mosaic.subframe_at(m, 0, 3, 5) == 3);
    CHECK(has(error_of([&] { (void)mosaic.arrange(5); }), "at most 4 subframes"));

    // its own checks name the key
    capture_meta bad = m;
    bad.subframes[2].layout_params.set("cell", 7.0);
    CHECK(has(error_of([&] { mosaic.validate(bad, 1); }), "subframes[2].layout_parameters.cell"));
    bad = m;
    bad.subframes[1].layout_params.set("period", 2.0);
    CHECK(has(error_of([&] { mosaic.validate(bad, 1); }), "has \"period\""));
    bad = m;
    bad.subframes[3].layout_params.set("cell", 0.0);
    CHECK(has(error_of([&] { mosaic.validate(bad, 1); }), "already another subframe's"));
}

TEST_CASE("the registry refuses a layout whose arrangement contradicts itself, naming the fault") {
    layout_registry reg;
    broken_mosaic twice;
    twice.how = broken_mosaic::fault::same_cell;
    const std::string e1 = error_of([&] { reg.add<broken_mosaic>(twice); });
    CHECK(has(e1, "refused \"broken_mosaic\""));
    CHECK(has(e1, "same samples"));
    broken_mosaic input;
    input.how = broken_mosaic::fault::shared_input;
    CHECK(has(error_of([&] { reg.add<broken_mosaic>(input); }), "sensor input 0 in the same"));
    bad_range_mosaic range;
    range.how = broken_mosaic::fault::cell_out_of_range;
    const std::string e3 = error_of([&] { reg.add<bad_range_mosaic>(range); });
    CHECK(has(e3, "subframe 1 is never measured"));
    CHECK_FALSE(reg.contains("broken_mosaic"));
    // the nearly identical, sound layout registers
    broken_mosaic sound;
    CHECK_NOTHROW(reg.add<broken_mosaic>(sound));
    CHECK(reg.contains("broken_mosaic"));
}

TEST_CASE("an unknown layout is an error listing the known ones") {
    const std::string e = error_of([] { (void)layout_registry::global().make("mosaic3x3"); });
    CHECK(has(e, "unknown sensor layout \"mosaic3x3\""));
    CHECK(has(e, "\"sequential\""));
}

TEST_CASE("built-in layouts refuse layout parameters by key") {
    const any_layout seq = layout_registry::global().make("sequential");
    capture_meta m = arranged(seq, 3);
    m.subframes[1].layout_params.set("cell", 1.0);
    CHECK(
        has(error_of([&] { seq.validate(m, 3); }), "subframes[1].layout_parameters has \"cell\""));
}

TEST_CASE("flags are demultiplexed as flags: exactly the samples an output value is made of") {
    std::mt19937 rng(7);
    for (const char* name : {"sequential", "checkerboard", "dual_sensor", "mosaic2x2"}) {
        CAPTURE(name);
        const any_layout layout = std::string(name) == "mosaic2x2"
                                      ? any_layout(mosaic2x2{})
                                      : layout_registry::global().make(name);
        const int n = std::string(name) == "mosaic2x2" ? 4 : 3;
        const capture_meta m = arranged(layout, n);
        const int W = m.width, H = m.height, P = m.plane_count();
        // a few flagged samples
        plane_stack<std::uint8_t> flags(P, H, W, std::vector<std::uint8_t>(std::size_t(P) * W * H));
        for (auto& f : flags.pixels)
            f = rng() % 4 == 0 ? 1 : 0;
        for (int j = 0; j < n; ++j) {
            CAPTURE(j);
            image_buffer<std::uint8_t> got(W, H, 0);
            layout.demultiplex_mask(m, flags, j, got.view());
            // brute force: an impulse at each flagged sample, on a plane of ones (a
            // guide for the checkerboard), marks every output it moves
            image_buffer<std::uint8_t> expected(W, H, 0);
            const int p = m.subframes[std::size_t(j)].plane;
            for (int qy = 0; qy < H; ++qy)
                for (int qx = 0; qx < W; ++qx) {
                    if (!flags.view(p)(qx, qy)) continue;
                    raw_planes base(P, H, W, std::vector<float>(std::size_t(P) * W * H, 1.0f));
                    raw_planes kicked = base;
                    kicked.view(p)(qx, qy) = 2.0f;
                    image_buffer<float> a(W, H), b(W, H);
                    image_buffer<std::uint8_t> va(W, H), vb(W, H);
                    layout.demultiplex(m, base, j, a.view(), va.view());
                    layout.demultiplex(m, kicked, j, b.view(), vb.view());
                    for (std::size_t i = 0; i < a.pixels.size(); ++i)
                        if (va.pixels[i] && vb.pixels[i] && a.pixels[i] != b.pixels[i])
                            expected.pixels[i] = 1;
                }
            std::size_t missed = 0, extra = 0, flagged = 0;
            for (std::size_t i = 0; i < got.pixels.size(); ++i) {
                missed += expected.pixels[i] && !got.pixels[i];
                extra += got.pixels[i] && !expected.pixels[i];
                flagged += got.pixels[i];
            }
            CHECK(missed == 0);
            // the dual sensor's footprint may name a sample of zero weight; nothing else
            if (std::string(name) != "dual_sensor") CHECK(extra == 0);
            CHECK(flagged > 0);
        }
    }
}

TEST_CASE("identity layouts hand their planes over as they stand") {
    const any_layout seq = layout_registry::global().make("sequential");
    const any_layout cb = layout_registry::global().make("checkerboard");
    const any_layout ds = layout_registry::global().make("dual_sensor");
    CHECK(seq.identity_plane(arranged(seq, 3), 2) == 2);
    CHECK(cb.identity_plane(arranged(cb, 3), 0) == -1);
    const capture_meta dm = arranged(ds, 4);
    CHECK(ds.identity_plane(dm, 2) == 2);
    CHECK(ds.identity_plane(dm, 3) == -1);
    const any_layout mosaic{mosaic2x2{}};
    CHECK(mosaic.identity_plane(arranged(mosaic, 4), 0) == -1);
}
