// Layouts a program registers itself, through the capture sequencer and the
// simulated camera without any change to the library: the 2x2 mosaic of
// examples/mosaic2x2.hpp (three subframes in the cells of one plane, driven
// at once from three sensor inputs), its capture checked against the
// simulator's direct rendering and read back from its folder, and a layout
// without arrange(), which the sequencer refuses with the reason.
#include <doctest/doctest.h>

#include <dtof/core/constants.hpp>
#include <dtof/drivers/capture_folder.hpp>
#include <dtof/drivers/capture_sequencer.hpp>
#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/sim_renderer.hpp>
#include <dtof/drivers/simulated_camera.hpp>
#include <dtof/drivers/usbtmc_device.hpp>
#include <dtof/io/capture.hpp>
#include <dtof/layout/arrangement.hpp>
#include <dtof/layout/checks.hpp>
#include <dtof/layout/registry.hpp>
#include <dtof/layout/sequential.hpp>
#include <dtof/sim/plans.hpp>
#include <dtof/sim/presets.hpp>
#include <dtof/sim/render.hpp>
#include <dtof/sim/scenes.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "../../examples/mosaic2x2.hpp"
#include "temp_folder.hpp"

using namespace dtof::drivers;

namespace {

/// Whole planes, one per subframe, like sequential, but without arrange():
/// its captures are built by hand.
struct planes_by_hand {
    static constexpr std::string_view name = "planes_by_hand";
    int subframe_at(const dtof::capture_meta& m, int plane, int, int) const {
        return dtof::layout_checks::subframe_of_plane(m, plane);
    }
    std::array<double, 2> scene_position(const dtof::capture_meta&, int, int x, int y) const {
        return {static_cast<double>(x), static_cast<double>(y)};
    }
    void validate(const dtof::capture_meta& m, int plane_count) const {
        dtof::layout_checks::frame_and_planes(name, m, plane_count);
        dtof::layout_checks::one_plane_per_subframe(name, m, false);
    }
    void demultiplex(const dtof::capture_meta& m, const dtof::raw_planes& raw, int subframe,
                     dtof::image_view<float> out, dtof::image_view<std::uint8_t> valid) const {
        dtof::sequential{}.demultiplex(m, raw, subframe, out, valid);
    }
};

void register_layouts() {
    auto& r = dtof::layout_registry::global();
    if (!r.contains(mosaic2x2::name)) r.add<mosaic2x2>();
    if (!r.contains(planes_by_hand::name)) r.add<planes_by_hand>();
}

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

template <class F>
std::string sequence_message(F&& f) {
    try {
        f();
    } catch (const sequence_error& e) {
        return e.what();
    }
    return "(no sequence_error)";
}

usbtmc_options fast() {
    usbtmc_options o;
    o.timeout = milliseconds(3);
    o.status_poll_interval = milliseconds(0);
    return o;
}

/// Emulated two-channel generators, ready to put in a rig.
struct generators {
    std::vector<std::unique_ptr<emulated_generator>> emus;
    std::vector<std::unique_ptr<usbtmc_device>> tmcs;
    std::vector<std::unique_ptr<signal_generator>> gens;
    explicit generators(int n) {
        for (int i = 0; i < n; ++i) {
            emus.push_back(
                std::make_unique<emulated_generator>(generator_family::keysight_trueform, 2));
            tmcs.push_back(std::make_unique<usbtmc_device>(*emus.back(), usbtmc_quirks{}, fast()));
            gens.push_back(std::make_unique<signal_generator>(*tmcs.back()));
        }
    }
    std::vector<signal_generator*> rig() const {
        std::vector<signal_generator*> out;
        for (const auto& g : gens)
            out.push_back(g.get());
        return out;
    }
};

sequencer_config simulated_clock(const dtof::frequency_plan& plan) {
    sequencer_config c;
    c.simulated_spacing_s = 2 * plan.exposure_s();
    c.settle = std::chrono::microseconds(0);
    return c;
}

/// Three sensor inputs: generator 0 channel 2, generator 1 channels 1 and 2
/// (the illumination is generator 0 channel 1).
std::vector<output_route> three_inputs() {
    return {{0, 2, 1.0, 0.0}, {1, 1, 1.0, 0.0}, {1, 2, 1.0, 0.0}};
}

const auto plan = dtof::make_plan(30e6, 1.5e-3);

} // namespace

TEST_CASE("a registered mosaic: default subframes in cells 0..2 of plane 0, one exposure") {
    register_layouts();
    const auto names = dtof::layout_registry::global().names();
    CHECK(std::find(names.begin(), names.end(), "mosaic2x2") != names.end());
    const auto sf = default_subframes(plan, "mosaic2x2");
    const auto seq = default_subframes(plan, "sequential");
    REQUIRE(sf.size() == 3);
    for (std::size_t j = 0; j < 3; ++j) {
        CAPTURE(j);
        CHECK(sf[j].plane == 0);
        CHECK(sf[j].pixels == dtof::pixel_set::all);
        CHECK(sf[j].sensor == 0);
        REQUIRE(sf[j].layout_params.number("cell"));
        CHECK(*sf[j].layout_params.number("cell") == static_cast<double>(j));
        // the plan is the same for every layout
        CHECK(sf[j].sensor_frequency_hz == seq[j].sensor_frequency_hz);
        CHECK(sf[j].phase_rad == seq[j].phase_rad);
    }
    CHECK(exposure_groups(sf, "mosaic2x2") == std::vector<std::vector<int>>{{0, 1, 2}});
    const auto placed = subframe_placements(sf, "mosaic2x2");
    REQUIRE(placed.size() == 3);
    for (int j = 0; j < 3; ++j) {
        CHECK(placed[static_cast<std::size_t>(j)].slot == 0);
        CHECK(placed[static_cast<std::size_t>(j)].input == j);
    }
    // Listed in another order, each subframe keeps its cell's input.
    const std::vector<dtof::subframe> reversed{sf[2], sf[1], sf[0]};
    CHECK(subframe_placements(reversed, "mosaic2x2")[0].input == 2);
    CHECK(exposure_groups(reversed, "mosaic2x2") == std::vector<std::vector<int>>{{0, 1, 2}});
    // A subframe outside the layout's placements is named with the one expected.
    auto off = sf;
    off[1].layout_params.set("cell", 7.0);
    const auto msg = sequence_message([&] { (void)exposure_groups(off, "mosaic2x2"); });
    CHECK(contains(msg, "subframe 1 (plane 0, pixels \"all\", sensor 0, layout parameters "
                        "{\"cell\": 7}) is not where layout \"mosaic2x2\" arranges"));
    CHECK(contains(msg, "{\"cell\": 1}"));
}

TEST_CASE("the simulated camera composes a mosaic exposure cell by cell") {
    register_layouts();
    // Each subframe renders a constant plane: 10 + its cell.
    auto render = compose_subframes(
        [](const dtof::subframe& s, double) {
            rendered_plane p;
            p.difference_e = dtof::image_buffer<float>(
                4, 4, 10.0f + static_cast<float>(*s.layout_params.number("cell")));
            return p;
        },
        4, 4, "mosaic2x2");
    simulated_camera cam(render, 4, 4);
    cam.set_exposure(1e-3);
    cam.start();
    exposure_request r;
    r.subframes = default_subframes(plan, "mosaic2x2");
    cam.trigger(r);
    const auto f = cam.read_frame(std::chrono::milliseconds(1));
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            const int cell = mosaic2x2::cell_at(x, y);
            CAPTURE(x);
            CAPTURE(y);
            CHECK(f.difference_e(x, y) == (cell < 3 ? 10.0f + static_cast<float>(cell) : 0.0f));
        }
    const subframe_renderer blank = [](const dtof::subframe&, double) { return rendered_plane{}; };
    CHECK_THROWS_AS(compose_subframes(blank, 4, 4, "rows"), camera_error);
}

TEST_CASE("a mosaic capture: too few sensor inputs refused first, enough give the simulator's "
          "rendering") {
    register_layouts();
    const auto preset = dtof::sim::mini();
    const auto plan = dtof::make_plan(preset.frequency_hz, preset.exposure_s);
    const int w = preset.camera.width, h = preset.camera.height;
    // The simulator's own path over the whole capture.
    dtof::sim::meta_request req;
    req.plan = plan;
    req.layout = "mosaic2x2";
    req.width = w;
    req.height = h;
    req.timing.spacing_s = 2 * plan.exposure_s();
    const auto meta = dtof::sim::make_meta(req);
    const auto scene = dtof::sim::make_scene("target");
    const dtof::sim::device dev{preset.camera, preset.sensor, preset.light};
    dtof::sim::render_options opt;
    opt.noise = false;
    const auto direct = dtof::sim::render(scene, dev, meta, dtof::layout_of(meta), opt);

    // The sequencer driving emulated generators and a simulated camera.
    generators g(2);
    simulator_setup s;
    s.scene = scene;
    s.device = dev;
    s.illumination_hz = plan.illumination_hz();
    s.layout = "mosaic2x2";
    s.options = opt;
    simulated_camera cam(simulator_renderer(s), w, h);
    capture_rig rig{g.rig(), {&cam}};
    const auto subframes = default_subframes(plan, "mosaic2x2");

    // The default config routes two sensor inputs; the mosaic drives three at once.
    sequencer_config two = simulated_clock(plan);
    const auto msg =
        sequence_message([&] { (void)acquire(plan, subframes, "mosaic2x2", two, rig); });
    CHECK(contains(msg, "layout \"mosaic2x2\" drives subframe 2 from sensor input 2 but only 2 "
                        "inputs are routed; route 3"));
    CHECK(g.emus[0]->phase_syncs() == 0);
    CHECK(g.emus[1]->phase_syncs() == 0);

    sequencer_config cfg = simulated_clock(plan);
    cfg.sensor_inputs = three_inputs();
    const auto a = acquire(plan, subframes, "mosaic2x2", cfg, rig);
    // One exposure: both generators synced once, each input at its subframe's signal.
    CHECK(g.emus[0]->phase_syncs() == 1);
    CHECK(g.emus[1]->phase_syncs() == 1);
    CHECK(g.emus[0]->channel(2).frequency_hz == doctest::Approx(plan.heterodyne_hz()));
    CHECK(g.emus[1]->channel(1).frequency_hz == doctest::Approx(plan.illumination_hz()));
    // the generator's phase is that of a sine: psi = 0 is 90 deg, psi = pi/2 180 deg
    CHECK(g.emus[1]->channel(1).phase_deg == doctest::Approx(90.0));
    CHECK(g.emus[1]->channel(2).frequency_hz == doctest::Approx(plan.illumination_hz()));
    CHECK(g.emus[1]->channel(2).phase_deg == doctest::Approx(180.0));
    REQUIRE(a.cap.raw.planes == 1);
    const auto& m = a.cap.meta;
    CHECK(m.layout == "mosaic2x2");
    CHECK_FALSE(m.registration.has_value());
    REQUIRE(m.subframes.size() == 3);
    for (std::size_t j = 0; j < 3; ++j) {
        CAPTURE(j);
        CHECK(m.subframes[j].start_s == doctest::Approx(meta.subframes[j].start_s));
        CHECK(m.subframes[j].layout_params == meta.subframes[j].layout_params);
    }
    CHECK_NOTHROW(dtof::check_arrangement(dtof::layout_of(m), m));

    // Cell c of every block holds what the simulator renders for subframe c;
    // the fourth cell is measured by no subframe.
    REQUIRE(direct.cap.raw.pixels.size() == a.cap.raw.pixels.size());
    double worst = 0, scale = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double got = a.cap.raw.view(0)(x, y), want = direct.cap.raw.view(0)(x, y);
            if (mosaic2x2::cell_at(x, y) == 3) {
                CHECK(got == 0.0);
                continue;
            }
            CHECK(dtof::layout_of(m).subframe_at(m, 0, x, y) == mosaic2x2::cell_at(x, y));
            worst = std::max(worst, std::fabs(got - want));
            scale = std::max(scale, std::fabs(want));
        }
    MESSAGE("largest |driver - direct| = " << worst << " e of " << scale << " e");
    CHECK(scale > 100.0);
    CHECK(worst <= 1e-5 * scale);

    // The folder reads back as the same mosaic capture.
    dtof::drivers::test::temp_folder tmp;
    const auto dir = tmp.path / "mosaic";
    write_acquired(dir, a);
    const auto back = dtof::io::read_capture(dir);
    CHECK(back.meta.layout == "mosaic2x2");
    REQUIRE(back.meta.subframes.size() == 3);
    for (std::size_t j = 0; j < 3; ++j) {
        CAPTURE(j);
        CHECK(back.meta.subframes[j].plane == 0);
        CHECK(back.meta.subframes[j].layout_params == m.subframes[j].layout_params);
        CHECK(back.meta.subframes[j].sensor_frequency_hz == m.subframes[j].sensor_frequency_hz);
        CHECK(back.meta.subframes[j].phase_rad == m.subframes[j].phase_rad);
        CHECK(back.meta.subframes[j].start_s == m.subframes[j].start_s);
    }
    CHECK(back.raw.pixels == a.cap.raw.pixels);
}

TEST_CASE("layouts the sequencer cannot arrange are refused with the reason") {
    register_layouts();
    // Registered, but without arrange(): no default subframes, no capture.
    const auto none = sequence_message([] { (void)default_subframes(plan, "planes_by_hand"); });
    CHECK(contains(none, "layout \"planes_by_hand\" has no arrange(int) member"));
    CHECK(contains(none, "give it one"));
    auto by_hand = default_subframes(plan, "sequential");
    generators g(2);
    simulated_camera cam(
        [](std::span<const dtof::subframe>, double, int) {
            rendered_plane p;
            p.difference_e = dtof::image_buffer<float>(2, 2, 0.0f);
            return p;
        },
        2, 2);
    capture_rig rig{g.rig(), {&cam}};
    const auto refused = sequence_message(
        [&] { (void)acquire(plan, by_hand, "planes_by_hand", simulated_clock(plan), rig); });
    CHECK(contains(refused, "layout \"planes_by_hand\" has no arrange(int) member"));
    CHECK(g.emus[0]->phase_syncs() == 0);
    CHECK(contains(sequence_message([&] { (void)exposure_groups(by_hand, "planes_by_hand"); }),
                   "no arrange(int) member"));
    // Not registered: the known layouts are named, the program's own among them.
    const auto unknown = sequence_message([] { (void)default_subframes(plan, "rows"); });
    CHECK(contains(unknown, "unknown sensor layout \"rows\""));
    for (const char* known : {"\"checkerboard\"", "\"dual_sensor\"", "\"mosaic2x2\"",
                              "\"planes_by_hand\"", "\"sequential\""})
        CHECK(contains(unknown, known));
    CHECK(contains(
        sequence_message([&] { (void)acquire(plan, by_hand, "rows", simulated_clock(plan), rig); }),
        "unknown sensor layout \"rows\""));
    // More subframes than the mosaic holds: its own reason.
    std::vector<dtof::subframe> five(5);
    CHECK(contains(sequence_message([&] { (void)exposure_groups(five, "mosaic2x2"); }),
                   "a 2x2 block holds at most 4 subframes, not 5"));
}
