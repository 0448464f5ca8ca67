// The entry points of `dtof devices` and `dtof capture` (apps/src/hardware.hpp)
// and the end-to-end path through the simulator: `dtof devices` on a machine without instruments,
// plan parsing, `dtof capture` with the emulated generator and the simulated camera (and its
// replay), a layout the program registers (examples/mosaic2x2.hpp), usage errors, a device
// lost mid-capture leaving no folder, a noise-free capture equal to the simulator's direct
// rendering, and calibration sweeps through every dialect.
#include <doctest/doctest.h>

#include <dtof/calibrate/sweep.hpp>
#include <dtof/core/constants.hpp>
#include <dtof/drivers/capture_sequencer.hpp>
#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/sim_renderer.hpp>
#include <dtof/drivers/usbtmc_device.hpp>
#include <dtof/io/capture.hpp>
#include <dtof/layout/registry.hpp>
#include <dtof/layout/sequential.hpp>
#include <dtof/sim/plans.hpp>
#include <dtof/sim/presets.hpp>
#include <dtof/sim/scenes.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "../../examples/mosaic2x2.hpp"
#include "hardware.hpp"
#include "temp_folder.hpp"

using namespace dtof::drivers;
using dtof::drivers::test::temp_folder;
using dtof::tool::capture_args;
using dtof::tool::parse_plan_text;
using dtof::tool::run_capture;
using dtof::tool::run_devices;

namespace {
bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

capture_args small_sim(const std::filesystem::path& out) {
    capture_args o;
    o.out = out;
    o.preset = "pmd19k";
    o.scene = "wall";
    o.noise = false;
    return o;
}
} // namespace

TEST_CASE("dtof devices: says what it found, or plainly that nothing was, and returns 0") {
    std::ostringstream out, err;
    CHECK(run_devices(out, err) == 0);
    const std::string s = out.str();
    CHECK_FALSE(s.empty());
    if (!std::filesystem::exists("/dev/bus/usb")) {
        CHECK(contains(s, "No supported signal generator or camera found"));
        CHECK(contains(s, "no USB bus is visible"));
    }
}

TEST_CASE("plan text") {
    const auto p = parse_plan_text("30MHz,1.5ms");
    CHECK(p.k == 45000);
    CHECK(p.l == 45001);
    CHECK(p.exposure_ps == 1'500'000'000);
    const auto q = parse_plan_text(" 30e6 , 1.5e-3 , 2 ");
    CHECK(q.l - q.k == 2);
    CHECK(parse_plan_text("30000kHz,1500us").k == 45000);
    CHECK_THROWS_AS(parse_plan_text("30MHz"), dtof::error);
    CHECK_THROWS_AS(parse_plan_text("30XHz,1ms"), dtof::error);
    CHECK_THROWS_AS(parse_plan_text("30MHz,1ms,x"), dtof::error);
    CHECK_THROWS_AS(parse_plan_text("30MHz,1ms,0"), dtof::plan_error);
}

TEST_CASE("dtof capture: emulated generator, simulated camera, folder read back") {
    temp_folder tmp;
    const auto dir = tmp.path / "c1";
    std::ostringstream out, err;
    REQUIRE(run_capture(small_sim(dir), out, err) == 0);
    CHECK(err.str().empty());
    CHECK(contains(out.str(), "wrote"));
    const auto cap = dtof::io::read_capture(dir);
    REQUIRE(cap.meta.subframes.size() == 3);
    CHECK(cap.meta.width == 160);
    CHECK(cap.meta.height == 120);
    CHECK(cap.meta.subframes[0].sensor_frequency_hz == doctest::Approx(45001 / 1.5e-3));
    CHECK(cap.meta.subframes[2].phase_rad == doctest::Approx(dtof::pi / 2));
    CHECK(cap.meta.subframes[2].start_s == doctest::Approx(6e-3));
    CHECK(cap.meta.camera.has_value());
    // the simulated sensor's noise, in the documented keys (pmd19k: 30 e- read noise,
    // 25 e- per code, full well 1e5 e-)
    CHECK(cap.meta.read_noise_e == std::optional<double>(30.0));
    CHECK(cap.meta.adc_step_e == std::optional<double>(25.0));
    CHECK(cap.meta.full_well_e.has_value());

    SUBCASE("and replayed into a new capture with the same planes") {
        capture_args r;
        r.camera = "replay:" + dir.string();
        r.out = tmp.path / "c2";
        std::ostringstream o2, e2;
        REQUIRE(run_capture(r, o2, e2) == 0);
        const auto again = dtof::io::read_capture(r.out);
        CHECK(again.raw.pixels == cap.raw.pixels);
        CHECK(again.meta.read_noise_e == cap.meta.read_noise_e); // the replay keeps the noise
        CHECK(again.meta.subframes.size() == 3);
    }
}

TEST_CASE("dtof capture: checkerboard and dual sensor through the simulator") {
    temp_folder tmp;
    for (const char* layout : {"checkerboard", "dual_sensor"}) {
        CAPTURE(layout);
        auto o = small_sim(tmp.path / layout);
        o.layout = layout;
        std::ostringstream out, err;
        REQUIRE(run_capture(o, out, err) == 0);
        const auto cap = dtof::io::read_capture(o.out);
        CHECK(cap.meta.layout == layout);
        CHECK(cap.meta.subframes.size() == 3);
        CHECK(contains(out.str(), "generator 1"));
    }
}

TEST_CASE("dtof capture: a layout the program registers, with the sensor inputs it needs") {
    auto& registry = dtof::layout_registry::global();
    if (!registry.contains(mosaic2x2::name)) registry.add<mosaic2x2>();
    temp_folder tmp;
    // Three cells of the mosaic are driven at once; two inputs are routed by default.
    auto two = small_sim(tmp.path / "two");
    two.layout = "mosaic2x2";
    std::ostringstream out, err;
    CHECK(run_capture(two, out, err) == 1);
    CHECK(contains(err.str(), "layout \"mosaic2x2\" drives subframe 2 from sensor input 2 but "
                              "only 2 inputs are routed"));
    CHECK_FALSE(std::filesystem::exists(two.out));

    auto three = small_sim(tmp.path / "three");
    three.layout = "mosaic2x2";
    sequencer_config cfg;
    cfg.simulated_spacing_s = 2 * parse_plan_text(three.plan).exposure_s();
    cfg.settle = std::chrono::microseconds(0);
    cfg.sensor_inputs = {{0, 2, 1.0, 0.0}, {1, 1, 1.0, 0.0}, {1, 2, 1.0, 0.0}};
    three.sequencer = cfg;
    std::ostringstream out3, err3;
    REQUIRE_MESSAGE(run_capture(three, out3, err3) == 0, err3.str());
    const auto cap = dtof::io::read_capture(three.out);
    CHECK(cap.meta.layout == "mosaic2x2");
    CHECK(cap.raw.planes == 1);
    REQUIRE(cap.meta.subframes.size() == 3);
    for (std::size_t j = 0; j < 3; ++j) {
        CAPTURE(j);
        REQUIRE(cap.meta.subframes[j].layout_params.number("cell"));
        CHECK(*cap.meta.subframes[j].layout_params.number("cell") == static_cast<double>(j));
        CHECK(cap.meta.subframes[j].start_s == cap.meta.subframes[0].start_s);
    }
}

TEST_CASE("dtof capture: usage errors return 2, device errors 1, and leave no folder") {
    temp_folder tmp;
    std::ostringstream out, err;
    capture_args no_out;
    CHECK(run_capture(no_out, out, err) == 2);
    auto bad_layout = small_sim(tmp.path / "x");
    bad_layout.layout = "rows";
    CHECK(run_capture(bad_layout, out, err) == 2);
    CHECK(contains(err.str(), "--layout: no default subframes: unknown sensor layout \"rows\""));
    CHECK(contains(err.str(), "\"checkerboard\", \"dual_sensor\""));
    auto bad_gen = small_sim(tmp.path / "x");
    bad_gen.generator = "gpib";
    CHECK(run_capture(bad_gen, out, err) == 2);
    auto bad_cam = small_sim(tmp.path / "x");
    bad_cam.camera = "usb:vid=1";
    CHECK(run_capture(bad_cam, out, err) == 2);
    auto bad_plan = small_sim(tmp.path / "x");
    bad_plan.plan = "30MHz";
    CHECK(run_capture(bad_plan, out, err) == 2);

    auto lost = small_sim(tmp.path / "lost");
    lost.faults.lost_at = 60;
    std::ostringstream e2;
    CHECK(run_capture(lost, out, e2) == 1);
    CHECK(contains(e2.str(), "gone"));

    auto usb = small_sim(tmp.path / "usb");
    usb.generator = "usb:0957:2807";
    std::ostringstream e3;
    CHECK(run_capture(usb, out, e3) == 1);
    CHECK(contains(e3.str(), "dtof capture:"));

    auto replay_missing = small_sim(tmp.path / "r");
    replay_missing.camera = "replay:" + (tmp.path / "nothing").string();
    CHECK(run_capture(replay_missing, out, err) == 1);
    CHECK(tmp.entries() == 0);
}

TEST_CASE("noise-free: the driver path equals the simulator's direct rendering") {
    // The same capture two ways: dtof::sim::render over the whole meta (the
    // simulator's own path, subframes 3 ms apart), and the sequencer driving
    // an emulated generator and a simulated camera exposure by exposure.
    const auto preset = dtof::sim::pmd19k();
    const auto plan = dtof::make_plan(preset.frequency_hz, preset.exposure_s);
    dtof::sim::meta_request req;
    req.plan = plan;
    req.width = preset.camera.width;
    req.height = preset.camera.height;
    req.timing.spacing_s = 2 * plan.exposure_s();
    const auto meta = dtof::sim::make_meta(req);
    const auto scene = dtof::sim::make_scene("target");
    const dtof::sim::device dev{preset.camera, preset.sensor, preset.light};
    dtof::sim::render_options opt;
    opt.noise = false;
    const auto direct = dtof::sim::render(scene, dev, meta, dtof::sequential{}, opt);

    emulated_generator emu(generator_family::rigol_dg1000z);
    usbtmc_device tmc(emu);
    signal_generator gen(tmc);
    simulator_setup s;
    s.scene = scene;
    s.device = dev;
    s.illumination_hz = plan.illumination_hz();
    s.options = opt;
    simulated_camera cam(simulator_renderer(s), preset.camera.width, preset.camera.height);
    capture_rig rig{{&gen}, {&cam}};
    sequencer_config cfg;
    cfg.simulated_spacing_s = 2 * plan.exposure_s();
    cfg.settle = std::chrono::microseconds(0);
    const auto a = acquire(plan, default_subframes(plan, "sequential"), "sequential", cfg, rig);

    REQUIRE(a.cap.raw.pixels.size() == direct.cap.raw.pixels.size());
    for (std::size_t j = 0; j < meta.subframes.size(); ++j)
        CHECK(a.cap.meta.subframes[j].start_s ==
              doctest::Approx(meta.subframes[j].start_s).epsilon(1e-12));
    double worst = 0, scale = 0;
    for (std::size_t i = 0; i < direct.cap.raw.pixels.size(); ++i) {
        worst = std::max(worst, std::fabs(double(a.cap.raw.pixels[i]) - direct.cap.raw.pixels[i]));
        scale = std::max(scale, std::fabs(double(direct.cap.raw.pixels[i])));
    }
    MESSAGE("largest |driver - direct| = " << worst << " e of " << scale << " e");
    CHECK(scale > 100.0);
    CHECK(worst <= 1e-5 * scale);
}

TEST_CASE("dtof capture --sweep: every dialect reads back the offset frequencies and phases") {
    temp_folder tmp;
    for (const char* g : {"emulated:keysight", "emulated:rigol", "emulated:siglent"}) {
        CAPTURE(g);
        auto o = small_sim(tmp.path / (std::string("sweep_") + (g + 9)));
        o.generator = g;
        o.preset = "mini";
        o.rig.rig = "square_ish";
        o.target.distance_m = 1.3;
        o.sweep = "phases=4,frequency_offsets_hz=0,4.5,-3";
        std::ostringstream out, err;
        REQUIRE_MESSAGE(run_capture(o, out, err) == 0, err.str());
        CHECK(contains(out.str(), "sweep of 12 steps"));
        const auto steps = dtof::parse_sweep_spec(o.sweep).steps();
        const auto plan = parse_plan_text(o.plan);
        const auto nominal = default_subframes(plan, "sequential");
        for (std::size_t i = 0; i < steps.size(); ++i) {
            CAPTURE(i);
            char name[16];
            std::snprintf(name, sizeof name, "step_%03zu", i);
            const auto m = dtof::io::read_capture_meta(o.out / name);
            REQUIRE(m.subframes.size() == 3);
            for (std::size_t j = 0; j < 3; ++j) {
                CHECK(m.subframes[j].sensor_frequency_hz ==
                      nominal[j].sensor_frequency_hz + steps[i].frequency_offset_hz);
                CHECK(m.subframes[j].phase_rad ==
                      doctest::Approx(std::fmod(nominal[j].phase_rad + steps[i].phase_offset_rad,
                                                dtof::two_pi)));
            }
            CHECK(m.illumination_hz == plan.illumination_hz());
        }
    }
    // a rig needs the simulated camera; a bad sweep is a usage error
    auto replay = small_sim(tmp.path / "r");
    replay.camera = "replay:" + (tmp.path / "sweep_rigol" / "step_000").string();
    replay.rig.rig = "square_ish";
    std::ostringstream out, err;
    CHECK(run_capture(replay, out, err) == 2);
    CHECK(contains(err.str(), "--camera sim"));
    auto bad = small_sim(tmp.path / "b");
    bad.sweep = "phases=4,frequency_offsets_hz=1,1";
    CHECK(run_capture(bad, out, err) == 2);
    CHECK(contains(err.str(), "listed twice"));
    CHECK_FALSE(std::filesystem::exists(tmp.path / "b"));
}
