// `dtof simulate` with a rig's hidden physics and sweeps, and `dtof capture
// --sweep` with the emulated generator and the simulated camera, run as a
// program: meta.json holds only what was programmed, the truth files hold the
// rig, a sweep writes one capture folder per step with the offsets asked for,
// the same rig in every step and independent noise, and the capture path
// produces what the simulator produces.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dtof/calibrate/sweep.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/io/npy.hpp"
#include "dtof/sim/rig.hpp"

#include "tool_runner.hpp"

namespace fs = std::filesystem;
using namespace cli_test;

namespace {

/// Every key anywhere in a JSON document, lower case as written.
void collect_keys(const nlohmann::json& j, std::vector<std::string>& keys) {
    if (j.is_object())
        for (auto it = j.begin(); it != j.end(); ++it) {
            keys.push_back(it.key());
            collect_keys(it.value(), keys);
        }
    else if (j.is_array())
        for (const auto& v : j)
            collect_keys(v, keys);
}

nlohmann::json read_json(const fs::path& p) {
    return nlohmann::json::parse(slurp(p));
}

std::vector<float> npy(const fs::path& p, std::vector<std::size_t>* shape = nullptr) {
    auto a = dtof::io::read_npy_as_float(p);
    if (shape) *shape = a.shape;
    return a.data;
}

bool have_capture() {
    return run_tool("capture --help").status == 0;
}

} // namespace

TEST_CASE("a rig's capture: meta.json holds what was programmed, the truth files the rig") {
    const fs::path dir = work_dir() / "rig_plate";
    const auto r = run_tool("simulate --scene plane --preset mini --rig square_ish "
                            "--exposure-error 3e-4 --target-distance 1.25 --target-speed -3 "
                            "--noise off --supersampling 1 --out " +
                            quoted(dir.string()));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const auto meta = read_json(dir / "meta.json");
    std::vector<std::string> keys;
    collect_keys(meta, keys);
    for (const auto& k : keys) {
        CAPTURE(k);
        CHECK(k.find("exposure_error") == std::string::npos);
        CHECK(k.find("fixed") == std::string::npos);
        CHECK(k.find("gain_spread") == std::string::npos);
        CHECK(k.find("rig") == std::string::npos);
        CHECK(k != "sensor"); // no device description
        CHECK(k != "light");
        CHECK(k != "demodulation_contrast");
    }
    // the nominal (sine) harmonics, not the rig's
    const auto m = dtof::io::read_capture_meta(dir);
    for (const auto* h : {&m.sensor_harmonics, &m.illumination_harmonics}) {
        REQUIRE(h->size() == 1);
        CHECK((*h)[0] == dtof::harmonic{1.0, 0.0});
    }
    CHECK(m.exposure_s == 1.5e-3); // as programmed

    const auto truth = read_json(dir / "truth_rig.json");
    const auto sq = dtof::sim::square_ish_rig();
    REQUIRE(truth["sensor_harmonics"].size() == 5);
    for (std::size_t n = 0; n < 5; ++n) {
        CHECK(truth["sensor_harmonics"][n][0].get<double>() == sq.sensor_harmonics[n].amplitude);
        CHECK(truth["sensor_harmonics"][n][1].get<double>() == sq.sensor_harmonics[n].phase_rad);
        CHECK(truth["illumination_harmonics"][n][0].get<double>() ==
              sq.illumination_harmonics[n].amplitude);
    }
    CHECK(truth["exposure_error"].get<double>() == 3e-4);
    CHECK(truth["fixed_pattern"]["max_rad"].get<double>() == 0.1);
    CHECK(truth["gain"]["spread"].get<double>() == 0.02);
    std::vector<std::size_t> shape;
    const auto delay = npy(dir / "truth_fixed_pattern_rad.npy", &shape);
    CHECK(shape == std::vector<std::size_t>{18, 24});
    const auto gain = npy(dir / "truth_gain.npy", &shape);
    CHECK(shape == std::vector<std::size_t>{18, 24});
    CHECK(delay == dtof::sim::fixed_pattern_map(sq, 24, 18).pixels);
    CHECK(gain == dtof::sim::gain_map(sq, 24, 18).pixels);
    // a reader still reads the folder
    CHECK(dtof::io::validate_capture(dir).empty());
    // the plate: 1.25 m at t = 0 moving away at 3 m/s (more along oblique rays)
    const auto v = npy(dir / "truth_velocity.npy");
    for (float x : v) {
        CHECK(x <= -3.0f + 1e-5f);
        CHECK(x >= -3.0f * 1.25f); // 1 / cos of the corner ray: 1.21
    }

    SUBCASE("the options are checked") {
        CHECK(run_tool("simulate --scene wall --preset mini --rig squareish --out " +
                       quoted((work_dir() / "x1").string()))
                  .status == 2);
        CHECK(run_tool("simulate --scene fan --preset mini --target-distance 1 --out " +
                       quoted((work_dir() / "x2").string()))
                  .status == 2);
        CHECK(run_tool("simulate --scene wall --preset mini --target-speed 2 --out " +
                       quoted((work_dir() / "x3").string()))
                  .status == 2);
        CHECK(run_tool("simulate --scene wall --preset mini --gain-spread 1.5 --out " +
                       quoted((work_dir() / "x4").string()))
                  .status == 2);
        const auto bad = run_tool("simulate --scene wall --preset mini --sweep phases=0 --out " +
                                  quoted((work_dir() / "x5").string()));
        CHECK(bad.status == 2);
        CHECK(bad.err.find("phases must be at least 1") != std::string::npos);
        CHECK_FALSE(fs::exists(work_dir() / "x5"));
    }
}

TEST_CASE("a moving flat plate at a chosen distance and speed reconstructs to its truth") {
    const fs::path dir = work_dir() / "plate_q", res = work_dir() / "plate_q_result";
    const auto r = run_tool("simulate --scene plane --target-distance 1.25 --target-speed -3 "
                            "--plan quadrature --preset mini --noise off --supersampling 1 "
                            "--no-falloff --out " +
                            quoted(dir.string()));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const auto rec =
        run_tool("reconstruct " + quoted(dir.string()) + " --quiet --out " + quoted(res.string()));
    REQUIRE_MESSAGE(rec.status == 0, rec.err);
    const auto e = read_json(res / "result.json")["errors"];
    CHECK(e["valid_pixels"].get<int>() == 24 * 18);
    CHECK(e["velocity_mps"]["max_abs"].get<double>() < 1e-5);
    CHECK(e["depth_m"]["max_abs"].get<double>() < 1e-5);
    const auto v = npy(res / "velocity.npy");
    CHECK(v[9 * 24 + 12] == doctest::Approx(-3.0).epsilon(0.01)); // near the axis
}

TEST_CASE("a 24-step sweep: the offsets asked for, the same rig, independent noise") {
    const fs::path dir = work_dir() / "sweep24";
    const std::string common = "simulate --scene wall --target-distance 1.5 --preset mini "
                               "--rig square_ish --supersampling 1 --seed 5 ";
    const auto r = run_tool(common + "--sweep phases=8,frequency_offsets_hz=0,4,-4 --out " +
                            quoted(dir.string()));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const auto steps = dtof::parse_sweep_spec("phases=8,frequency_offsets_hz=0,4,-4").steps();
    const auto nominal = dtof::io::read_capture_meta(dir / "step_000");
    const auto sweep = read_json(dir / "sweep.json");
    REQUIRE(sweep["steps"].size() == 24);
    std::vector<fs::path> folders;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_directory()) folders.push_back(e.path());
    CHECK(folders.size() == 24);
    const auto delay0 = slurp(dir / "step_000" / "truth_fixed_pattern_rad.npy");
    const auto gain0 = slurp(dir / "step_000" / "truth_gain.npy");
    for (std::size_t i = 0; i < 24; ++i) {
        CAPTURE(i);
        char name[16];
        std::snprintf(name, sizeof name, "step_%03zu", i);
        const fs::path step = dir / name;
        REQUIRE(fs::exists(step / "meta.json"));
        CHECK(sweep["steps"][i]["folder"].get<std::string>() == name);
        const auto m = dtof::io::read_capture_meta(step);
        REQUIRE(m.subframes.size() == nominal.subframes.size());
        for (std::size_t j = 0; j < m.subframes.size(); ++j) {
            const double want_phase =
                std::fmod(nominal.subframes[j].phase_rad + steps[i].phase_offset_rad, dtof::two_pi);
            CHECK(m.subframes[j].phase_rad == doctest::Approx(want_phase).epsilon(1e-12));
            CHECK(m.subframes[j].sensor_frequency_hz ==
                  nominal.subframes[j].sensor_frequency_hz + steps[i].frequency_offset_hz);
            CHECK(m.subframes[j].start_s == nominal.subframes[j].start_s);
        }
        CHECK(m.illumination_hz == nominal.illumination_hz);
        const auto doc = read_json(step / "meta.json");
        CHECK(doc["sweep_step"]["index"].get<std::size_t>() == i);
        CHECK(doc["sweep_step"]["phase_offset_rad"].get<double>() == steps[i].phase_offset_rad);
        CHECK(doc["sweep_step"]["frequency_offset_hz"].get<double>() ==
              steps[i].frequency_offset_hz);
        CHECK(slurp(step / "truth_fixed_pattern_rad.npy") == delay0);
        CHECK(slurp(step / "truth_gain.npy") == gain0);
    }
    CHECK(steps[8].frequency_offset_hz == 4.0);
    CHECK(steps[16].frequency_offset_hz == -4.0);

    // The noise: each step's samples minus their expectation (the same sweep
    // without noise) differ from step to step.
    const fs::path clean = work_dir() / "sweep8_clean";
    const auto c =
        run_tool(common + "--noise off --sweep phases=8 --out " + quoted(clean.string()));
    REQUIRE_MESSAGE(c.status == 0, c.err);
    std::vector<std::vector<double>> residual;
    for (const char* name : {"step_000", "step_001"}) {
        const auto noisy = dtof::io::read_capture(dir / name);
        const auto exact = dtof::io::read_capture(clean / name);
        std::vector<double> d;
        for (std::size_t i = 0; i < noisy.raw.pixels.size(); ++i)
            d.push_back(double(noisy.raw.pixels[i]) - exact.raw.pixels[i]);
        residual.push_back(d);
    }
    double s00 = 0, s11 = 0, s01 = 0;
    for (std::size_t i = 0; i < residual[0].size(); ++i) {
        s00 += residual[0][i] * residual[0][i];
        s11 += residual[1][i] * residual[1][i];
        s01 += residual[0][i] * residual[1][i];
    }
    CHECK(s00 > 0);
    CHECK(s11 > 0);
    const double correlation = s01 / std::sqrt(s00 * s11);
    MESSAGE("noise correlation between steps 0 and 1: " << correlation);
    CHECK(std::fabs(correlation) < 0.15); // independent: 1296 samples, sigma 0.03

    SUBCASE("an existing sweep is replaced only when asked") {
        const auto again = run_tool(common + "--sweep phases=2 --out " + quoted(dir.string()));
        CHECK(again.status == 1);
        CHECK(fs::exists(dir / "step_023"));
        const auto over =
            run_tool(common + "--sweep phases=2 --overwrite --out " + quoted(dir.string()));
        CHECK(over.status == 0);
        CHECK_FALSE(fs::exists(dir / "step_002"));
        CHECK(fs::exists(dir / "step_001" / "meta.json"));
    }
}

TEST_CASE(
    "capture --sweep: the emulated generator and the simulated camera give the simulator's sweep") {
    if (!have_capture()) {
        MESSAGE("dtof was built without the drivers: skipped");
        return;
    }
    const std::string spec = "phases=4,frequency_offsets_hz=0,4.5,-3";
    const std::string rig = "--scene wall --target-distance 1.4 --preset mini --rig square_ish "
                            "--exposure-error 2e-4 --noise off ";
    const fs::path sim = work_dir() / "sweep_sim", cap = work_dir() / "sweep_cap";
    const auto a = run_tool("simulate " + rig + "--supersampling 1 --sweep " + spec + " --out " +
                            quoted(sim.string()));
    REQUIRE_MESSAGE(a.status == 0, a.err);
    for (const char* generator : {"emulated:keysight", "emulated:rigol", "emulated:siglent"}) {
        CAPTURE(generator);
        fs::remove_all(cap);
        const auto b = run_tool("capture --generator " + std::string(generator) + " " + rig +
                                "--sweep " + spec + " --out " + quoted(cap.string()));
        REQUIRE_MESSAGE(b.status == 0, b.err);
        for (int i = 0; i < 12; ++i) {
            CAPTURE(i);
            char name[16];
            std::snprintf(name, sizeof name, "step_%03d", i);
            const auto s = dtof::io::read_capture(sim / name);
            const auto c = dtof::io::read_capture(cap / name);
            REQUIRE(s.meta.subframes.size() == c.meta.subframes.size());
            for (std::size_t j = 0; j < s.meta.subframes.size(); ++j) {
                CHECK(c.meta.subframes[j].sensor_frequency_hz ==
                      doctest::Approx(s.meta.subframes[j].sensor_frequency_hz).epsilon(1e-15));
                CHECK(c.meta.subframes[j].phase_rad ==
                      doctest::Approx(s.meta.subframes[j].phase_rad).epsilon(1e-12));
                CHECK(c.meta.subframes[j].start_s ==
                      doctest::Approx(s.meta.subframes[j].start_s).epsilon(1e-12));
            }
            // the simulated camera's rig is written beside its capture, as the simulator's
            CHECK(slurp(cap / name / "truth_fixed_pattern_rad.npy") ==
                  slurp(sim / name / "truth_fixed_pattern_rad.npy"));
            CHECK(slurp(cap / name / "truth_gain.npy") == slurp(sim / name / "truth_gain.npy"));
            CHECK(read_json(cap / name / "truth_rig.json") ==
                  read_json(sim / name / "truth_rig.json"));
            REQUIRE(c.raw.pixels.size() == s.raw.pixels.size());
            double worst = 0, scale = 0;
            for (std::size_t k = 0; k < s.raw.pixels.size(); ++k) {
                worst = std::max(worst, std::fabs(double(c.raw.pixels[k]) - s.raw.pixels[k]));
                scale = std::max(scale, std::fabs(double(s.raw.pixels[k])));
            }
            CHECK(scale > 100.0);
            CHECK(worst <= 1e-5 * scale);
        }
    }
}
