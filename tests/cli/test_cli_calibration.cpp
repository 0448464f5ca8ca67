// `dtof calibrate`, `dtof info CAL` and `dtof reconstruct --calibration`, run
// as a program: usage errors exit with 2, bad data with 1, each with one line
// on stderr, and nothing is written when the inputs cannot be used.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "dtof/io/calibration.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/io/npy.hpp"
#include "dtof/io/result.hpp"

#include "tool_runner.hpp"

namespace fs = std::filesystem;
using namespace cli_test;

namespace {

bool has(const std::string& text, const std::string& part) {
    if (text.find(part) != std::string::npos) return true;
    MESSAGE("\"" << part << "\" not in: " << text);
    return false;
}

constexpr int W = 4, H = 3;

/// A small capture of the paper's three subframes, noise-free.
fs::path small_capture() {
    static const fs::path dir = [] {
        dtof::capture c;
        c.meta.width = W;
        c.meta.height = H;
        c.meta.exposure_s = 1.5e-3;
        c.meta.illumination_hz = 30e6;
        c.meta.layout = "sequential";
        c.meta.noise_free = true;
        c.meta.subframes = {{30e6 + 1 / 1.5e-3, 0.0, 0.0, 0},
                            {30e6, 0.0, 0.0, 1},
                            {30e6, 1.5707963267948966, 0.0, 2}};
        c.raw = {3, H, W, std::vector<float>(3 * W * H, 100.0f)};
        c.raw.pixels[0] = 120.0f;
        const fs::path d = work_dir() / "capture";
        dtof::io::write_capture(d, c);
        return d;
    }();
    return dir;
}

dtof::calibration small_calibration(dtof::calibration_method method, int width = W) {
    dtof::calibration c;
    c.method = method;
    c.plan = dtof::calibration_plan::of(dtof::io::read_capture_meta(small_capture()));
    c.plan.width = width;
    c.created_utc = "2026-12-15T08:00:00Z";
    c.fixed_pattern_rad = dtof::image_buffer<float>(width, H, 0.01f);
    c.residuals.rms_map = dtof::image_buffer<float>(width, H, 3.0f);
    c.rig.correlation_harmonics = {{1.0, 0.0}, {0.05, 0.5}};
    c.rig.exposure_s = 1.5e-3 * (1 + 2e-6);
    c.steps = {{0.0, 0.0, 1e-3, 0.01, 0.02, 0.3}, {2.0, 5.0, 2e-3, 0.02, 0.03, 0.4}};
    c.residuals.normalised_rms = 1.1;
    c.residuals.rms_e = 4.5;
    c.residuals.readings = 72;
    c.residuals.pixels = 12;
    if (method == dtof::calibration_method::paper) {
        c.paper.static_offsets = {{0, {0.1, 0.2, 0.3}}};
        c.paper.phase_polynomial =
            dtof::plane_stack<float>(3, H, width, std::vector<float>(3 * H * width, 0.5f));
        c.paper.doppler_gain = dtof::image_buffer<float>(width, H, 1.02f);
    }
    return c;
}

} // namespace

TEST_CASE("info CAL describes a calibration folder") {
    const fs::path rig = work_dir() / "info_rig", paper = work_dir() / "info_paper";
    dtof::io::write_calibration(rig, small_calibration(dtof::calibration_method::rig_model));
    dtof::io::write_calibration(paper, small_calibration(dtof::calibration_method::paper));
    auto r = run_tool("info " + quoted(rig.string()));
    CHECK(r.status == 0);
    CHECK(r.err.empty());
    CHECK(has(r.out, "calibration: method rig_model, created 2026-12-15T08:00:00Z"));
    CHECK(has(r.out, "plan: 4 x 3 pixels, layout \"sequential\""));
    CHECK(has(r.out, "n=2 (0.05, 0.5 rad)"));
    CHECK(has(r.out, "relative to the programmed 0.0015 s"));
    CHECK(has(r.out, "sweep: 2 steps, 2 distinct phase offsets, 2 distinct frequency offsets"));
    CHECK(has(r.out, "valid: yes"));
    r = run_tool("info " + quoted(paper.string()));
    CHECK(r.status == 0);
    CHECK(has(r.out, "phase polynomial: degree 2"));
    CHECK(has(r.out, "static offset tables: subframe 0 (3 entries"));

    // A broken calibration folder: status 1, one line naming the file.
    fs::remove(paper / "doppler_gain.npy");
    r = run_tool("info " + quoted(paper.string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(has(r.err, "dtof info: "));
    CHECK(has(r.err, "doppler_gain.npy: file not found"));
}

TEST_CASE("calibrate: bad usage exits with 2 and one line on stderr") {
    const std::string cap = quoted(small_capture().string());
    const std::string out = " --out " + quoted((work_dir() / "never").string());
    for (const std::string& args : {
             "calibrate --target-depth 1m" + out,
             "calibrate " + cap + out,
             "calibrate " + cap + " --target-depth 1m --target-depth-map d.npy" + out,
             "calibrate " + cap + " --target-depth 1parsec" + out,
             "calibrate " + cap + " --target-depth -1m" + out,
             "calibrate " + cap + " --target-depth 0" + out,
             "calibrate " + cap + " --target-depth 1m --harmonics 0" + out,
             "calibrate " + cap + " --target-depth 1m --harmonics many" + out,
             "calibrate " + cap + " --target-depth 1m --polynomial-degree 12" + out,
             "calibrate " + cap + " --target-depth 1m --method magic" + out,
             "calibrate " + cap + " --target-depth 1m",
         }) {
        CAPTURE(args);
        const auto r = run_tool(args);
        CHECK(r.status == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.rfind("dtof calibrate", 0) == 0);
    }
    CHECK_FALSE(fs::exists(work_dir() / "never"));
    // Centimetres are metres too.
    const auto r = run_tool("calibrate " + cap + " --target-depth 120cm --harmonics 0" + out);
    CHECK(has(r.err, "--harmonics must be from 1 to 9, got 0"));
}

TEST_CASE("calibrate: bad data exits with 1, and nothing is written") {
    const std::string cap = quoted(small_capture().string());
    const fs::path out = work_dir() / "cal_out";
    const std::string to = " --out " + quoted(out.string());
    // A capture that cannot be read.
    auto r = run_tool("calibrate " + cap + " " + quoted((work_dir() / "missing").string()) +
                      " --target-depth 1m" + to);
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(has(r.err, "missing/meta.json: file not found"));
    // A depth map of another size than the captures.
    const fs::path map = work_dir() / "depth.npy";
    dtof::io::write_npy(map, {H + 1, W}, std::vector<float>((H + 1) * W, 1.0f));
    r = run_tool("calibrate " + cap + " --target-depth-map " + quoted(map.string()) + to);
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(has(r.err, "depth.npy: shape (4, 4) where (3, 4) was expected"));
    // One capture is no sweep: the fit refuses it.
    r = run_tool("calibrate " + cap + " --target-depth 1m" + to);
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(has(r.err, "dtof calibrate: "));
    CHECK_FALSE(fs::exists(out));
    // An output that is not a calibration folder is refused before the work.
    fs::create_directories(work_dir() / "not_cal");
    std::ofstream(work_dir() / "not_cal" / "notes.txt") << "keep";
    r = run_tool("calibrate " + cap + " --target-depth 1m --overwrite --out " +
                 quoted((work_dir() / "not_cal").string()));
    CHECK(r.status == 1);
    CHECK(has(r.err, "not a calibration folder (it has no calibration.json)"));
    CHECK(slurp(work_dir() / "not_cal" / "notes.txt") == "keep");
}

TEST_CASE("reconstruct --calibration: a missing, broken or foreign calibration fails first") {
    const std::string cap = quoted(small_capture().string());
    const fs::path res = work_dir() / "res";
    const std::string to = " --out " + quoted(res.string());
    auto r = run_tool("reconstruct " + cap + to + " --calibration " +
                      quoted((work_dir() / "no_cal").string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(has(r.err, "dtof reconstruct: "));
    CHECK(has(r.err, "no_cal/calibration.json: file not found"));
    CHECK_FALSE(fs::exists(res));

    const fs::path broken = work_dir() / "broken_cal";
    dtof::io::write_calibration(broken, small_calibration(dtof::calibration_method::rig_model));
    {
        const std::string bytes = slurp(broken / "fixed_pattern_rad.npy");
        std::ofstream(broken / "fixed_pattern_rad.npy", std::ios::binary | std::ios::trunc)
            << bytes.substr(0, bytes.size() - 4);
    }
    r = run_tool("reconstruct " + cap + to + " --calibration " + quoted(broken.string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(has(r.err, "fixed_pattern_rad.npy: truncated"));
    CHECK_FALSE(fs::exists(res));

    const fs::path foreign = work_dir() / "foreign_cal";
    dtof::io::write_calibration(foreign,
                                small_calibration(dtof::calibration_method::rig_model, W + 2));
    r = run_tool("reconstruct " + cap + to + " --calibration " + quoted(foreign.string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(has(r.err, "the capture is 4 x 3 pixels, the calibration 6 x 3"));
    CHECK_FALSE(fs::exists(res));
}

TEST_CASE("reconstruct --calibration: result.json names the calibration applied") {
    const fs::path cal = work_dir() / "good_cal", res = work_dir() / "res_cal";
    dtof::io::write_calibration(cal, small_calibration(dtof::calibration_method::rig_model));
    const auto r = run_tool("reconstruct " + quoted(small_capture().string()) + " --quiet --out " +
                            quoted(res.string()) + " --calibration " + quoted(cal.string()));
    REQUIRE(r.status == 0);
    CHECK(r.err.empty());
    const auto info = dtof::io::read_result(res).info;
    REQUIRE(info.contains("calibration"));
    CHECK(info["calibration"]["path"] == cal.string());
    CHECK(info["calibration"]["method"] == "rig_model");
    CHECK(info["calibration"]["created_utc"] == "2026-12-15T08:00:00Z");
    CHECK(info["calibration"]["applied"].is_array());
}

namespace {

/// RMS of (map - truth) over the pixels finite in both, and how many they are.
std::pair<double, std::size_t> rms_against(const fs::path& map, const fs::path& truth) {
    const auto a = dtof::io::read_npy<float>(map);
    const auto t = dtof::io::read_npy<float>(truth);
    REQUIRE(a.data.size() == t.data.size());
    double s = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i)
        if (std::isfinite(a.data[i]) && std::isfinite(t.data[i])) {
            s += (a.data[i] - t.data[i]) * (a.data[i] - t.data[i]);
            ++n;
        }
    return {n ? std::sqrt(s / static_cast<double>(n)) : 0.0, n};
}

} // namespace

TEST_CASE("a simulated rig: sweep, calibrate, and reconstruct a moving plate with it") {
    // The square_ish rig: harmonics to the 5th in both signals, an exposure error of
    // 3e-4 and a fixed pattern up to 0.1 rad, none of it in meta.json.
    const std::string rig = " --preset mini --plan quadrature --rig square_ish "
                            "--exposure-error 3e-4 --noise off ";
    const fs::path sweep = work_dir() / "rig_sweep", cal = work_dir() / "rig_cal";
    auto r = run_tool("simulate --scene wall --target-distance 1.25" + rig +
                      "--sweep phases=8,frequency_offsets_hz=0,4,-4 --out " + quoted(sweep));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    std::string steps;
    for (int i = 0; i < 24; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "step_%03d", i);
        steps += " " + quoted((sweep / name).string());
    }
    r = run_tool("calibrate --target-depth-map " + quoted(sweep / "step_000" / "truth_depth.npy") +
                 " --out " + quoted(cal) + steps);
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(has(r.out, "method rig_model"));
    r = run_tool("info " + quoted(cal));
    CHECK(r.status == 0);
    CHECK(has(r.out, "correlation harmonics"));

    const fs::path plate = work_dir() / "rig_plate";
    r = run_tool("simulate --scene plane --target-distance 2.7 --target-speed -12 --no-falloff" +
                 rig + "--out " + quoted(plate));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const fs::path plain = work_dir() / "rig_plain", fixed = work_dir() / "rig_fixed";
    REQUIRE(run_tool("reconstruct " + quoted(plate) + " --out " + quoted(plain)).status == 0);
    r = run_tool("reconstruct " + quoted(plate) + " --calibration " + quoted(cal) + " --out " +
                 quoted(fixed));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(has(r.out, "calibration: each pixel's fixed-pattern phase removed"));
    const auto [v0, n0] = rms_against(plain / "velocity.npy", plate / "truth_velocity.npy");
    const auto [v1, n1] = rms_against(fixed / "velocity.npy", plate / "truth_velocity.npy");
    const auto [d0, m0] = rms_against(plain / "depth.npy", plate / "truth_depth.npy");
    const auto [d1, m1] = rms_against(fixed / "depth.npy", plate / "truth_depth.npy");
    MESSAGE("uncalibrated: " << n0 << " valid, velocity RMS " << v0 << " m/s, depth RMS " << d0
                             << " m; calibrated: " << n1 << " valid, velocity RMS " << v1
                             << " m/s, depth RMS " << d1 << " m");
    // measured: 31 of 432 valid, 1.06 m/s, 58 mm -> 432 valid, 0.06 m/s, 0.45 mm (the
    // sweep's wall is at one distance: see docs/calibration.md, "Which target")
    CHECK(n1 == 24u * 18u);
    CHECK(n0 < n1 / 2);
    CHECK(v1 < 0.1);
    CHECK(d1 < 1e-3);
    if (n0 > 0) {
        CHECK(v0 > 0.5);
        CHECK(d0 > 0.02);
    }

    // the paper's method through the same command
    r = run_tool("calibrate --method paper --target-depth-map " +
                 quoted(sweep / "step_000" / "truth_depth.npy") + " --out " +
                 quoted(work_dir() / "rig_cal_paper") + steps);
    CHECK_MESSAGE(r.status == 0, r.err);
    CHECK(has(r.out, "method paper"));
}
