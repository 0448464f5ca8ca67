// The capture sequencer through emulated generators and simulated cameras:
// what each exposure programs, when it starts, the assembled capture, the
// folder written and read back by dtof::io, and an injected device loss that
// leaves no folder. With the simulator available, a noise-free capture
// equals the simulator's own rendering of the same capture.
#include <doctest/doctest.h>

#include <dtof/core/constants.hpp>
#include <dtof/core/error.hpp>
#include <dtof/drivers/capture_folder.hpp>
#include <dtof/drivers/capture_sequencer.hpp>
#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/simulated_camera.hpp>
#include <dtof/drivers/usbtmc_device.hpp>
#include <dtof/io/capture.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include "temp_folder.hpp"

using namespace dtof::drivers;

namespace {

usbtmc_options fast() {
    usbtmc_options o;
    o.timeout = milliseconds(3);
    o.status_poll_interval = milliseconds(0);
    return o;
}

struct bench {
    std::vector<std::unique_ptr<emulated_generator>> emus;
    std::vector<std::unique_ptr<usbtmc_device>> tmcs;
    std::vector<std::unique_ptr<signal_generator>> gens;
    std::vector<std::unique_ptr<simulated_camera>> cams;
    std::vector<std::vector<dtof::subframe>> rendered; ///< what each render call received
    capture_rig rig;

    bench(int generators, int cameras, int w = 4, int h = 2, emulator_faults faults = {}) {
        for (int i = 0; i < generators; ++i) {
            emus.push_back(std::make_unique<emulated_generator>(
                generator_family::keysight_trueform, 2, i == 0 ? faults : emulator_faults{}));
            tmcs.push_back(std::make_unique<usbtmc_device>(*emus.back(), usbtmc_quirks{}, fast()));
            gens.push_back(std::make_unique<signal_generator>(*tmcs.back()));
            rig.generators.push_back(gens.back().get());
        }
        // Each pixel holds 100 * plane-in-exposure-order + sensor + the subframe's phase.
        auto render = [this, w, h](std::span<const dtof::subframe> sfs, double, int sensor) {
            rendered.emplace_back(sfs.begin(), sfs.end());
            rendered_plane p;
            float v = 0;
            for (const auto& s : sfs)
                if (s.sensor == sensor)
                    v = static_cast<float>(100.0 * static_cast<double>(rendered.size()) + sensor +
                                           s.phase_rad);
            p.difference_e = dtof::image_buffer<float>(w, h, v);
            p.intensity_e = dtof::image_buffer<float>(w, h, 2 * v);
            return p;
        };
        for (int s = 0; s < cameras; ++s) {
            cams.push_back(std::make_unique<simulated_camera>(render, w, h, s));
            rig.cameras.push_back(cams.back().get());
        }
    }
};

sequencer_config simulated_clock(const dtof::frequency_plan& plan) {
    sequencer_config c;
    c.simulated_spacing_s = 2 * plan.exposure_s();
    c.settle = std::chrono::microseconds(0);
    return c;
}

const auto plan = dtof::make_plan(30e6, 1.5e-3);

} // namespace

TEST_CASE("exposure groups per layout") {
    const auto seq = default_subframes(plan, "sequential");
    CHECK(exposure_groups(seq, "sequential") == std::vector<std::vector<int>>{{0}, {1}, {2}});
    const auto cb = default_subframes(plan, "checkerboard");
    CHECK(exposure_groups(cb, "checkerboard") == std::vector<std::vector<int>>{{0, 1}, {2}});
    const auto ds = default_subframes(plan, "dual_sensor");
    CHECK(exposure_groups(ds, "dual_sensor") == std::vector<std::vector<int>>{{0, 1}, {2}});
    CHECK(seq[0].sensor_frequency_hz == plan.heterodyne_hz());
    CHECK(seq[1].sensor_frequency_hz == plan.illumination_hz());
    CHECK(seq[2].phase_rad == doctest::Approx(dtof::pi / 2));
    CHECK(cb[1].pixels == dtof::pixel_set::odd);
    CHECK(ds[1].sensor == 1);
    CHECK_THROWS_AS(default_subframes(plan, "rows"), sequence_error);
}

TEST_CASE("sequential capture: programs, phase syncs, timing and planes") {
    bench b(1, 1);
    const auto subframes = default_subframes(plan, "sequential");
    const auto a = acquire(plan, subframes, "sequential", simulated_clock(plan), b.rig);
    const double T = plan.exposure_s();
    const auto& m = a.cap.meta;
    REQUIRE(m.subframes.size() == 3);
    CHECK(m.width == 4);
    CHECK(m.height == 2);
    CHECK(m.exposure_s == T);
    CHECK(m.illumination_hz == plan.illumination_hz());
    CHECK(m.layout == "sequential");
    // tau = 0 (no settle), exposures 2 T apart.
    CHECK(m.subframes[0].start_s == doctest::Approx(0.0));
    CHECK(m.subframes[1].start_s == doctest::Approx(2 * T));
    CHECK(m.subframes[2].start_s == doctest::Approx(4 * T));
    CHECK(m.reference_time_s == doctest::Approx(0.0));
    // The renderer saw each subframe at its start on the common axis.
    REQUIRE(b.rendered.size() == 3);
    CHECK(b.rendered[1][0].start_s == doctest::Approx(2 * T));
    // Planes hold the frames: 100 * call + phase.
    CHECK(a.cap.raw.planes == 3);
    CHECK(a.cap.raw.plane(0)[0] == doctest::Approx(100.0));
    CHECK(a.cap.raw.plane(2)[7] == doctest::Approx(300.0 + dtof::pi / 2));
    CHECK(a.cap.intensity.plane(2)[0] == doctest::Approx(2 * (300.0 + dtof::pi / 2)));
    // The instrument: illumination at f_g on channel 1, last sensor program on channel 2.
    const auto& emu = *b.emus[0];
    CHECK(emu.phase_syncs() == 3);
    CHECK(emu.channel(1).frequency_hz == doctest::Approx(30e6));
    CHECK(emu.channel(1).phase_deg == doctest::Approx(90.0));
    CHECK(emu.channel(2).frequency_hz == doctest::Approx(30e6));
    CHECK(emu.channel(2).phase_deg == doctest::Approx(180.0));
    CHECK(emu.queued_errors() == 0);
    CHECK(a.log.host_sync_s.size() == 3);
}

TEST_CASE("the settle time is rounded up to whole beat cycles") {
    bench b(1, 1);
    auto cfg = simulated_clock(plan);
    cfg.settle = std::chrono::microseconds(100); // T / |l - k| = 1.5 ms
    const auto a = acquire(plan, default_subframes(plan, "sequential"), "sequential", cfg, b.rig);
    CHECK(a.log.tau_s == doctest::Approx(1.5e-3));
    CHECK(a.cap.meta.subframes[0].start_s == doctest::Approx(1.5e-3));
    CHECK(a.cap.meta.subframes[1].start_s == doctest::Approx(1.5e-3 + 3e-3));
    // The beat completes whole cycles before every exposure.
    for (const auto& s : a.cap.meta.subframes) {
        const double cycles = (plan.heterodyne_hz() - plan.illumination_hz()) * s.start_s;
        CHECK(std::fabs(cycles - std::round(cycles)) < 1e-6);
    }
}

TEST_CASE("host clock: a real settle wait, bounded") {
    bench b(1, 1);
    sequencer_config cfg;
    cfg.settle = std::chrono::microseconds(1000);
    const auto t0 = std::chrono::steady_clock::now();
    const auto a = acquire(plan, default_subframes(plan, "sequential"), "sequential", cfg, b.rig);
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CHECK(took >= 3 * 1.5e-3);
    CHECK(took < 5.0);
    for (std::size_t i = 1; i < a.log.host_sync_s.size(); ++i)
        CHECK(a.log.host_sync_s[i] >= a.log.host_sync_s[i - 1]);
    sequencer_config too_long;
    too_long.settle = std::chrono::microseconds(20'000'000);
    CHECK_THROWS_AS(
        acquire(plan, default_subframes(plan, "sequential"), "sequential", too_long, b.rig),
        sequence_error);
}

TEST_CASE("sensor frequencies off the plan: refused unless asked, then phased on the common axis") {
    // A calibration sweep's +4 Hz: 45000.006 periods per exposure. Restarted
    // by each sync, the channel would lag a free-running one by 2 pi 4 Hz n T
    // after n exposures; the sequencer programs it ahead by that much.
    auto subframes = default_subframes(plan, "sequential");
    for (auto& s : subframes)
        s.sensor_frequency_hz += 4.0;
    const double T = plan.exposure_s();
    {
        bench b(1, 1);
        CHECK_THROWS_AS(acquire(plan, subframes, "sequential", simulated_clock(plan), b.rig),
                        dtof::plan_error);
    }
    bench nominal(1, 1), offset(1, 1);
    auto cfg = simulated_clock(plan);
    (void)acquire(plan, default_subframes(plan, "sequential"), "sequential", cfg, nominal.rig);
    cfg.off_plan_sensor_frequencies = true;
    const auto a = acquire(plan, subframes, "sequential", cfg, offset.rig);
    // meta.json describes cos(2 pi f t + psi) on the common axis: the nominal phases
    for (std::size_t j = 0; j < 3; ++j) {
        CHECK(a.cap.meta.subframes[j].phase_rad == subframes[j].phase_rad);
        CHECK(a.cap.meta.subframes[j].sensor_frequency_hz == subframes[j].sensor_frequency_hz);
    }
    CHECK(offset.emus[0]->channel(2).frequency_hz == doctest::Approx(30e6 + 4.0).epsilon(1e-12));
    CHECK(offset.emus[0]->channel(1).frequency_hz == doctest::Approx(30e6));
    // the last exposure starts 4 T after the first: programmed 2 pi 4 Hz 4 T ahead
    const double lead_deg = 360.0 * 4.0 * 4.0 * T;
    double d = offset.emus[0]->channel(2).phase_deg - nominal.emus[0]->channel(2).phase_deg;
    d = std::remainder(d, 360.0);
    CHECK(std::fabs(d) == doctest::Approx(lead_deg).epsilon(1e-3));
    CHECK(offset.emus[0]->queued_errors() == 0);
}

TEST_CASE("sensor frequencies off the plan, host clock: meta.json records the restarted phase") {
    bench b(1, 1);
    auto subframes = default_subframes(plan, "sequential");
    for (auto& s : subframes)
        s.sensor_frequency_hz -= 3.0;
    sequencer_config cfg;
    cfg.settle = std::chrono::microseconds(0);
    cfg.off_plan_sensor_frequencies = true;
    const auto a = acquire(plan, subframes, "sequential", cfg, b.rig);
    const double T = plan.exposure_s();
    for (std::size_t j = 0; j < 3; ++j) {
        CAPTURE(j);
        const auto& m = a.cap.meta.subframes[j];
        const double n = std::round((m.start_s - a.log.tau_s) / T);
        // f T = whole + frac; the restart lag is 2 pi frac n
        const double periods = m.sensor_frequency_hz * T;
        const double lag = dtof::two_pi * n * (periods - std::round(periods));
        const double want = std::remainder(subframes[j].phase_rad - lag, dtof::two_pi);
        CHECK(std::remainder(m.phase_rad - want, dtof::two_pi) == doctest::Approx(0.0).scale(1.0));
        // the renderer got the same phase the capture records
        CHECK(b.rendered[j][0].phase_rad == m.phase_rad);
    }
}

TEST_CASE("checkerboard: both modulations at once on the two sensor inputs") {
    bench b(2, 1);
    const auto a = acquire(plan, default_subframes(plan, "checkerboard"), "checkerboard",
                           simulated_clock(plan), b.rig);
    CHECK(a.cap.raw.planes == 2);
    CHECK(b.emus[0]->phase_syncs() == 2);
    CHECK(b.emus[1]->phase_syncs() == 1); // the odd sites are driven in the first exposure only
    // Generator 1 channel 2 drove subframe 1: homodyne at psi = 0 (90 deg).
    CHECK(b.emus[1]->channel(2).frequency_hz == doctest::Approx(30e6));
    CHECK(b.emus[1]->channel(2).phase_deg == doctest::Approx(90.0));
    // Its illumination channel mirrors generator 0 only if routed there: it was not.
    CHECK_FALSE(b.emus[1]->channel(1).output);
    REQUIRE(b.rendered.size() == 2);
    CHECK(b.rendered[0].size() == 2);
    CHECK(a.cap.meta.subframes[0].start_s == a.cap.meta.subframes[1].start_s);
}

TEST_CASE("dual sensor: two cameras exposed at once") {
    bench b(2, 2);
    const auto a = acquire(plan, default_subframes(plan, "dual_sensor"), "dual_sensor",
                           simulated_clock(plan), b.rig);
    CHECK(a.cap.raw.planes == 3);
    CHECK(a.cap.meta.registration.has_value());
    // Exposure 0: sensor 0 (call 1) and sensor 1 (call 2) -> planes 0 and 1.
    CHECK(a.cap.raw.plane(0)[0] == doctest::Approx(100.0));
    CHECK(a.cap.raw.plane(1)[0] == doctest::Approx(201.0));
    CHECK(a.cap.meta.subframes[0].start_s == a.cap.meta.subframes[1].start_s);
    CHECK(a.cap.meta.subframes[2].start_s == doctest::Approx(2 * plan.exposure_s()));
    bench one(2, 1);
    CHECK_THROWS_AS(acquire(plan, default_subframes(plan, "dual_sensor"), "dual_sensor",
                            simulated_clock(plan), one.rig),
                    sequence_error);
}

TEST_CASE("bad configurations are refused before any instrument is touched") {
    bench b(1, 1);
    auto sf = default_subframes(plan, "sequential");
    sf[2].plane = 4; // planes 2 and 3 unmeasured
    CHECK_THROWS_AS(acquire(plan, sf, "sequential", simulated_clock(plan), b.rig), sequence_error);
    CHECK(b.emus[0]->phase_syncs() == 0);
    // Checkerboard with only one generator routed for the odd sites.
    CHECK_THROWS_AS(acquire(plan, default_subframes(plan, "checkerboard"), "checkerboard",
                            simulated_clock(plan), b.rig),
                    sequence_error);
    // A sensor frequency that is not n / T is a plan error from the generator.
    auto off = default_subframes(plan, "sequential");
    off[0].sensor_frequency_hz += 1.0;
    CHECK_THROWS_AS(acquire(plan, off, "sequential", simulated_clock(plan), b.rig),
                    dtof::plan_error);
}

TEST_CASE("the folder written reads back with the right subframes") {
    bench b(1, 1);
    const auto subframes = default_subframes(plan, "sequential");
    const auto a = acquire(plan, subframes, "sequential", simulated_clock(plan), b.rig);
    dtof::drivers::test::temp_folder tmp;
    const auto dir = tmp.path / "capture";
    write_acquired(dir, a);
    nlohmann::json extra;
    const auto back = dtof::io::read_capture(dir, &extra);
    REQUIRE(back.meta.subframes.size() == 3);
    for (std::size_t j = 0; j < 3; ++j) {
        CHECK(back.meta.subframes[j].sensor_frequency_hz == subframes[j].sensor_frequency_hz);
        CHECK(back.meta.subframes[j].phase_rad == subframes[j].phase_rad);
        CHECK(back.meta.subframes[j].plane == subframes[j].plane);
        CHECK(back.meta.subframes[j].start_s == a.cap.meta.subframes[j].start_s);
    }
    CHECK(back.meta.exposure_s == plan.exposure_s());
    CHECK(back.raw.pixels == a.cap.raw.pixels);
    CHECK(back.intensity.pixels == a.cap.intensity.pixels);
    CHECK(extra.contains("acquisition"));
    // An existing capture is not replaced unless asked.
    CHECK_THROWS_AS(write_acquired(dir, a), dtof::error);
    CHECK_NOTHROW(write_acquired(dir, a, true));
}

TEST_CASE("a device lost mid-capture: an error, and no folder") {
    bench b(1, 1, 4, 2);
    // Well after identification and setup, during the sequence.
    b.emus[0]->faults().lost_at = b.emus[0]->transfers() + 100;
    dtof::drivers::test::temp_folder tmp;
    bool lost = false;
    try {
        const auto a = acquire(plan, default_subframes(plan, "sequential"), "sequential",
                               simulated_clock(plan), b.rig);
        write_acquired(tmp.path / "capture", a);
    } catch (const device_lost&) {
        lost = true;
    }
    CHECK(lost);
    CHECK(b.emus[0]->phase_syncs() >= 1); // it was lost after the first exposure began
    CHECK(tmp.entries() == 0);
}

TEST_CASE("the capture records the camera's noise description, and nothing it does not know") {
    bench b(1, 1);
    const auto subframes = default_subframes(plan, "sequential");
    const auto unknown = acquire(plan, subframes, "sequential", simulated_clock(plan), b.rig);
    CHECK_FALSE(unknown.cap.meta.read_noise_e.has_value());
    CHECK_FALSE(unknown.cap.meta.full_well_e.has_value());
    CHECK_FALSE(unknown.cap.meta.noise_free);

    b.cams[0]->set_noise({30.0, 25.0, 2000.0, 1e5, false});
    const auto known = acquire(plan, subframes, "sequential", simulated_clock(plan), b.rig);
    const auto& m = known.cap.meta;
    CHECK(m.read_noise_e == std::optional<double>(30.0));
    CHECK(m.adc_step_e == std::optional<double>(25.0));
    CHECK(m.dark_current_e_per_s == std::optional<double>(2000.0));
    CHECK(m.full_well_e == std::optional<double>(1e5));
    CHECK_FALSE(m.noise_free);
}

namespace {
std::string file_bytes(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
} // namespace

TEST_CASE("write_acquired writes the folder the sequencer wrote itself, byte for byte") {
    bench b(1, 1);
    b.cams[0]->set_noise({30.0, 25.0, 2000.0, 1e5, false});
    const auto a = acquire(plan, default_subframes(plan, "sequential"), "sequential",
                           simulated_clock(plan), b.rig);
    dtof::drivers::test::temp_folder tmp;
    write_acquired(tmp.path / "now", a);
    // What the sequencer's own writer (before the capture left it in memory)
    // put into the folder: the capture, and the log under "acquisition".
    nlohmann::json acq;
    acq["phase_origin"] = "each exposure follows its own phase sync by tau_s; start_s places it on "
                          "the common time axis in whole exposures";
    acq["tau_s"] = a.log.tau_s;
    acq["generators"] = a.log.generators;
    acq["cameras"] = a.log.cameras;
    acq["host_sync_s"] = a.log.host_sync_s;
    acq["host_start_s"] = a.log.host_start_s;
    nlohmann::json extra = nlohmann::json::object();
    extra["acquisition"] = acq;
    dtof::io::write_capture(tmp.path / "before", a.cap, nullptr, false, extra);
    std::size_t files = 0;
    for (const auto& e : std::filesystem::directory_iterator(tmp.path / "before")) {
        CAPTURE(e.path().filename().string());
        const auto now = tmp.path / "now" / e.path().filename();
        REQUIRE(std::filesystem::exists(now));
        CHECK(file_bytes(now) == file_bytes(e.path()));
        ++files;
    }
    CHECK(files >= 3); // meta.json, raw.npy, intensity.npy
    CHECK(static_cast<std::size_t>(
              std::distance(std::filesystem::directory_iterator(tmp.path / "now"),
                            std::filesystem::directory_iterator())) == files);
    const auto meta = nlohmann::json::parse(file_bytes(tmp.path / "now" / "meta.json"));
    CHECK(meta.at("read_noise_e") == 30.0);
    CHECK(meta.at("acquisition").at("tau_s") == a.log.tau_s);
}
