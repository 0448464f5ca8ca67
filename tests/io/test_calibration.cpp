// The calibration folder: both methods round trip bit for bit, every broken
// or partial folder is refused with a message naming the file, a failed
// write leaves the old folder, and describe_calibration says what was fitted.
#include <doctest/doctest.h>

#include <csignal>
#include <cstring>
#include <limits>
#include <string>
#include <sys/resource.h>
#include <vector>

#include <dtof/io/calibration.hpp>

#include "temp_dir.hpp"

namespace io = dtof::io;
namespace fs = std::filesystem;
using dtof_test::entries;
using dtof_test::error_of;
using dtof_test::slurp;
using dtof_test::spit;
using dtof_test::temp_dir;

namespace {

constexpr int W = 5, H = 4;
const float nan_f = std::numeric_limits<float>::quiet_NaN();
const double nan_d = std::numeric_limits<double>::quiet_NaN();

/// Values no decimal round trip of fewer than 9 digits keeps.
float awkward(int i) {
    return static_cast<float>(i) / 3.0f + 1e-7f * static_cast<float>(i * i);
}

dtof::calibration sample(dtof::calibration_method method) {
    dtof::calibration c;
    c.method = method;
    c.plan.width = W;
    c.plan.height = H;
    c.plan.layout = "sequential";
    c.plan.illumination_hz = 30e6;
    c.plan.exposure_s = 1.5e-3;
    c.plan.reference_time_s = 0.1 + 0.2;
    c.plan.subframes = {{30000666.666666668, 0.0, 0.0, 0},
                        {30e6, 0.0, 0.003, 1},
                        {30e6, 1.5707963267948966, 0.006, 2}};
    c.created_utc = "2026-12-15T08:00:00Z";
    c.fixed_pattern_rad = dtof::image_buffer<float>(W, H);
    c.residuals.rms_map = dtof::image_buffer<float>(W, H);
    for (int i = 0; i < W * H; ++i) {
        c.fixed_pattern_rad[std::size_t(i)] = 0.01f * awkward(i) - 0.05f;
        c.residuals.rms_map[std::size_t(i)] = 2.0f + awkward(i);
    }
    c.fixed_pattern_rad[7] = nan_f; // not calibrated
    c.residuals.rms_map[7] = nan_f;
    c.fixed_pattern_rad[3] = -0.0f;
    c.fixed_pattern_rad[4] = std::numeric_limits<float>::denorm_min();
    c.rig.correlation_harmonics = {{1.0, 0.0}, {0.1 + 0.2, -2.0 / 3.0}, {1e-300, 3.0}};
    c.rig.exposure_s = 1.5e-3 * (1 + 1e-5 / 3);
    c.rig.reference_leak = {{2e-5 / 3, 0.25}, {1e-6, -1.0 / 7}};
    for (int j = 0; j < 6; ++j) {
        dtof::calibration_step s;
        s.phase_offset_rad = 2.0 * 3.141592653589793 * (j % 3) / 3.0;
        s.frequency_offset_hz = j < 3 ? 0.0 : 10.0 / 3.0;
        s.depth_rms_m = 1e-3 * (j + 1) / 7.0;
        s.velocity_rms_mps = j == 2 ? nan_d : 0.01 * j;
        s.uncalibrated_depth_rms_m = 0.02 + j / 9.0;
        s.uncalibrated_velocity_rms_mps = 0.5 + j;
        c.steps.push_back(s);
    }
    c.residuals.normalised_rms = 1.0 / 3.0 + 1;
    c.residuals.rms_e = 17.25;
    c.residuals.readings = 12345678901ULL;
    c.residuals.pixels = W * H - 1;
    if (method == dtof::calibration_method::paper) {
        c.paper.static_offsets = {{0, {0.1, -0.2 / 3.0, 1e-17, 0.0}}, {2, {1.0 / 7.0}}};
        std::vector<float> poly(6 * W * H);
        for (std::size_t i = 0; i < poly.size(); ++i)
            poly[i] = awkward(int(i)) * (i % 2 ? -1.0f : 1.0f);
        poly[7] = nan_f; // where the fixed pattern is NaN
        c.paper.phase_polynomial = dtof::plane_stack<float>(6, H, W, std::move(poly));
        c.paper.doppler_gain = dtof::image_buffer<float>(W, H, 1.0f + 1.0f / 3.0f);
        c.paper.doppler_gain[7] = nan_f;
    }
    return c;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

bool same_double(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
}

void check_same(const dtof::calibration& a, const dtof::calibration& b) {
    CHECK(a.version == b.version);
    CHECK(a.method == b.method);
    CHECK(a.created_utc == b.created_utc);
    CHECK(a.plan.width == b.plan.width);
    CHECK(a.plan.height == b.plan.height);
    CHECK(a.plan.layout == b.plan.layout);
    CHECK(same_double(a.plan.illumination_hz, b.plan.illumination_hz));
    CHECK(same_double(a.plan.exposure_s, b.plan.exposure_s));
    CHECK(same_double(a.plan.reference_time_s, b.plan.reference_time_s));
    CHECK(a.plan.subframes == b.plan.subframes);
    CHECK(a.rig.correlation_harmonics == b.rig.correlation_harmonics);
    CHECK(same_double(a.rig.exposure_s, b.rig.exposure_s));
    CHECK(a.rig.reference_leak == b.rig.reference_leak);
    CHECK(same_bits(a.fixed_pattern_rad.pixels, b.fixed_pattern_rad.pixels));
    CHECK(a.fixed_pattern_rad.width == b.fixed_pattern_rad.width);
    CHECK(a.fixed_pattern_rad.height == b.fixed_pattern_rad.height);
    CHECK(same_bits(a.residuals.rms_map.pixels, b.residuals.rms_map.pixels));
    REQUIRE(a.steps.size() == b.steps.size());
    for (std::size_t i = 0; i < a.steps.size(); ++i) {
        CHECK(same_double(a.steps[i].phase_offset_rad, b.steps[i].phase_offset_rad));
        CHECK(same_double(a.steps[i].frequency_offset_hz, b.steps[i].frequency_offset_hz));
        CHECK(same_double(a.steps[i].depth_rms_m, b.steps[i].depth_rms_m));
        CHECK(same_double(a.steps[i].velocity_rms_mps, b.steps[i].velocity_rms_mps));
        CHECK(
            same_double(a.steps[i].uncalibrated_depth_rms_m, b.steps[i].uncalibrated_depth_rms_m));
        CHECK(same_double(a.steps[i].uncalibrated_velocity_rms_mps,
                          b.steps[i].uncalibrated_velocity_rms_mps));
    }
    CHECK(same_double(a.residuals.normalised_rms, b.residuals.normalised_rms));
    CHECK(same_double(a.residuals.rms_e, b.residuals.rms_e));
    CHECK(a.residuals.readings == b.residuals.readings);
    CHECK(a.residuals.pixels == b.residuals.pixels);
    REQUIRE(a.paper.static_offsets.size() == b.paper.static_offsets.size());
    for (std::size_t i = 0; i < a.paper.static_offsets.size(); ++i) {
        CHECK(a.paper.static_offsets[i].subframe == b.paper.static_offsets[i].subframe);
        CHECK(a.paper.static_offsets[i].per_magnitude == b.paper.static_offsets[i].per_magnitude);
    }
    CHECK(a.paper.phase_polynomial.planes == b.paper.phase_polynomial.planes);
    CHECK(same_bits(a.paper.phase_polynomial.pixels, b.paper.phase_polynomial.pixels));
    CHECK(same_bits(a.paper.doppler_gain.pixels, b.paper.doppler_gain.pixels));
}

/// calibration.json of `dir` parsed, changed by `edit`, written back.
template <class F>
void edit_json(const fs::path& dir, F edit) {
    auto doc = nlohmann::json::parse(slurp(dir / io::calibration_file));
    edit(doc);
    spit(dir / io::calibration_file, doc.dump(2));
}

/// The error reading `dir` after `damage` was done to a fresh copy of `c`.
template <class F>
std::string refused(const temp_dir& tmp, const dtof::calibration& c, F damage) {
    const fs::path dir = tmp / "damaged";
    fs::remove_all(dir);
    io::write_calibration(dir, c);
    damage(dir);
    return error_of([&] { io::read_calibration(dir); });
}

bool has(const std::string& text, const std::string& part) {
    if (text.find(part) != std::string::npos) return true;
    MESSAGE("\"" << part << "\" not in: " << text);
    return false;
}

} // namespace

TEST_CASE("calibration folder: both methods round trip bit for bit") {
    temp_dir tmp;
    for (auto method : {dtof::calibration_method::rig_model, dtof::calibration_method::paper}) {
        CAPTURE(dtof::to_string(method));
        const auto c = sample(method);
        const fs::path dir = tmp / dtof::to_string(method);
        io::write_calibration(dir, c);
        std::vector<std::string> files{"calibration.json", "fixed_pattern_rad.npy",
                                       "residual_rms_e.npy"};
        if (method == dtof::calibration_method::paper)
            files = {"calibration.json", "doppler_gain.npy", "fixed_pattern_rad.npy",
                     "phase_polynomial.npy", "residual_rms_e.npy"};
        CHECK(entries(dir) == files);
        const auto back = io::read_calibration(dir);
        check_same(c, back);
        // Written again, the folder is byte for byte the same.
        io::write_calibration(tmp / "again", back, true);
        for (const auto& f : files)
            CHECK(slurp(tmp / "again" / f) == slurp(dir / f));
        const auto doc = nlohmann::json::parse(slurp(dir / io::calibration_file));
        CHECK(doc["format"] == "dtof-calibration");
        CHECK(doc["version"] == 1);
        CHECK(doc["plan"]["subframes"].size() == 3);
        CHECK(doc["steps"][2]["velocity_rms_mps"].is_null());
        CHECK(io::read_npy<float>(dir / "fixed_pattern_rad.npy").shape ==
              std::vector<std::size_t>{H, W});
    }
    const auto poly = io::read_npy<float>(tmp / "paper" / "phase_polynomial.npy");
    CHECK(poly.shape == std::vector<std::size_t>{6, H, W});
}

TEST_CASE("calibration folder: a broken or partial folder is refused, naming the file") {
    temp_dir tmp;
    const auto rig = sample(dtof::calibration_method::rig_model);
    const auto paper = sample(dtof::calibration_method::paper);
    auto remove = [](const char* f) { return [f](const fs::path& d) { fs::remove(d / f); }; };

    // Missing files.
    CHECK(has(refused(tmp, rig, remove("calibration.json")),
              "calibration.json: file not found (every calibration folder has calibration.json)"));
    CHECK(has(refused(tmp, rig, remove("fixed_pattern_rad.npy")),
              "fixed_pattern_rad.npy: file not found"));
    CHECK(
        has(refused(tmp, rig, remove("residual_rms_e.npy")), "residual_rms_e.npy: file not found"));
    CHECK(has(refused(tmp, paper, remove("phase_polynomial.npy")),
              "phase_polynomial.npy: file not found"));
    CHECK(has(refused(tmp, paper, remove("doppler_gain.npy")), "doppler_gain.npy: file not found"));
    // A rig_model folder needs no paper files.
    CHECK(refused(tmp, rig, [](const fs::path&) {}) == "(no error)");

    // Broken npy files.
    CHECK(has(refused(tmp, rig,
                      [](const fs::path& d) {
                          const auto bytes = slurp(d / "fixed_pattern_rad.npy");
                          spit(d / "fixed_pattern_rad.npy", bytes.substr(0, bytes.size() - 5));
                      }),
              "fixed_pattern_rad.npy: truncated"));
    CHECK(has(
        refused(
            tmp, rig,
            [](const fs::path& d) {
                io::write_npy(d / "residual_rms_e.npy", {H, W}, std::vector<double>(W * H, 1.0));
            }),
        "residual_rms_e.npy: dtype mismatch"));
    CHECK(has(
        refused(
            tmp, rig,
            [](const fs::path& d) {
                io::write_npy(d / "fixed_pattern_rad.npy", {W, H}, std::vector<float>(W * H, 0.0f));
            }),
        "fixed_pattern_rad.npy: shape (5, 4) where (4, 5) was expected"));
    CHECK(has(refused(tmp, paper,
                      [](const fs::path& d) {
                          io::write_npy(d / "phase_polynomial.npy", {4, H, W},
                                        std::vector<float>(4 * W * H, 0.0f));
                      }),
              "phase_polynomial.npy: shape (4, 4, 5) where (6, 4, 5) was expected"));
    // Values a map may not hold.
    CHECK(has(refused(tmp, rig,
                      [](const fs::path& d) {
                          std::vector<float> v(W * H, 0.0f);
                          v[6] = std::numeric_limits<float>::infinity();
                          io::write_npy(d / "fixed_pattern_rad.npy", {H, W}, v);
                      }),
              "fixed_pattern_rad.npy: the value at [1, 1] (row, column) is infinite"));
    CHECK(has(
        refused(
            tmp, rig,
            [](const fs::path& d) {
                io::write_npy(d / "residual_rms_e.npy", {H, W}, std::vector<float>(W * H, -1.0f));
            }),
        "residual_rms_e.npy: the value at [0, 0] (row, column) is negative"));
    CHECK(has(
        refused(tmp, paper,
                [](const fs::path& d) {
                    io::write_npy(d / "doppler_gain.npy", {H, W}, std::vector<float>(W * H, nan_f));
                }),
        "doppler_gain.npy: the value at [0, 0] (row, column) is NaN where "
        "fixed_pattern_rad.npy calibrates the pixel"));

    // Broken calibration.json.
    auto json_error = [&](const dtof::calibration& c, auto edit) {
        return refused(tmp, c, [&](const fs::path& d) { edit_json(d, edit); });
    };
    using nlohmann::json;
    CHECK(has(json_error(rig, [](json& j) { j["plan"].erase("exposure_s"); }),
              "calibration.json: \"plan.exposure_s\" is missing"));
    CHECK(has(json_error(rig, [](json& j) { j.erase("steps"); }),
              "calibration.json: \"steps\" is missing"));
    CHECK(has(json_error(rig, [](json& j) { j["method"] = 3; }),
              "calibration.json: \"method\" must be \"rig_model\" or \"paper\", got an integer 3"));
    CHECK(has(json_error(rig, [](json& j) { j["method"] = "magic"; }),
              "calibration.json: \"method\" must be \"rig_model\" or \"paper\", got \"magic\""));
    CHECK(has(json_error(rig, [](json& j) { j["format"] = "dtof-capture"; }),
              "calibration.json: \"format\" must be \"dtof-calibration\", got \"dtof-capture\""));
    CHECK(has(json_error(rig, [](json& j) { j["version"] = 2; }),
              "calibration.json: \"version\" is 2: written by a newer dtof"));
    CHECK(has(json_error(rig, [](json& j) { j["rig"]["exposure_s"] = nullptr; }),
              "calibration.json: \"rig.exposure_s\" must be a positive finite number [s], got "
              "null"));
    CHECK(has(json_error(rig, [](json& j) { j["steps"][0]["phase_offset_rad"] = "0"; }),
              "calibration.json: \"steps[0].phase_offset_rad\" must be a finite number [rad]"));
    CHECK(has(json_error(rig, [](json& j) { j["plan"]["subframes"][1].erase("start_s"); }),
              "calibration.json: \"plan.subframes[1].start_s\" is missing"));
    CHECK(has(json_error(rig, [](json& j) { j["rig"].erase("reference_leak"); }),
              "calibration.json: \"rig.reference_leak\" is missing"));
    CHECK(has(json_error(rig, [](json& j) { j["rig"]["reference_leak"][1] = {1.0}; }),
              "calibration.json: \"rig.reference_leak[1]\" must be an [amplitude, phase_rad] "
              "pair"));
    CHECK(has(json_error(rig, [](json& j) { j["rig"]["correlation_harmonics"] = json::array(); }),
              "calibration.json: \"rig.correlation_harmonics\" must be a non-empty array"));
    CHECK(has(json_error(paper, [](json& j) { j["paper"]["static_offsets"][1]["subframe"] = 3; }),
              "calibration.json: \"paper.static_offsets[1].subframe\" must be the index of a "
              "subframe of the plan, got 3"));
    CHECK(has(json_error(paper, [](json& j) { j.erase("paper"); }),
              "calibration.json: \"paper\" is missing"));
    // NaN where a number is required (strict JSON has none; Python writes it).
    CHECK(has(refused(tmp, rig,
                      [](const fs::path& d) {
                          auto text = slurp(d / io::calibration_file);
                          const auto at = text.find("\"rms_e\": ");
                          REQUIRE(at != std::string::npos);
                          const auto end = text.find_first_of(",\n}", at + 9);
                          text.replace(at + 9, end - at - 9, "NaN");
                          spit(d / io::calibration_file, text);
                      }),
              "calibration.json: \"residuals.rms_e\" is NaN"));
    CHECK(has(refused(tmp, rig,
                      [](const fs::path& d) {
                          const auto text = slurp(d / io::calibration_file);
                          spit(d / io::calibration_file, text.substr(0, text.size() / 2));
                      }),
              "calibration.json: not valid JSON"));
    // Sizes that disagree with the plan.
    CHECK(has(json_error(rig, [](json& j) { j["plan"]["width"] = 6; }),
              "fixed_pattern_rad.npy: shape (4, 5) where (4, 6) was expected"));
    CHECK(has(json_error(paper, [](json& j) { j["paper"]["polynomial_degree"] = 3; }),
              "phase_polynomial.npy: shape (6, 4, 5) where (4, 4, 5) was expected"));
}

TEST_CASE("calibration folder: written whole or not at all") {
    temp_dir tmp;
    const fs::path dir = tmp / "cal";
    const auto old = sample(dtof::calibration_method::paper);
    io::write_calibration(dir, old);
    const std::string old_json = slurp(dir / io::calibration_file);

    // An existing folder is replaced only when asked.
    auto next = sample(dtof::calibration_method::paper);
    next.created_utc = "2026-12-16T08:00:00Z";
    CHECK(has(error_of([&] { io::write_calibration(dir, next); }), "already exists"));
    CHECK(slurp(dir / io::calibration_file) == old_json);

    // A calibration the reader would refuse is refused before anything is written.
    auto bad = next;
    bad.fixed_pattern_rad.pixels.pop_back();
    CHECK(has(error_of([&] { io::write_calibration(dir, bad, true); }),
              "fixed_pattern_rad.npy: the fixed pattern has 19 values"));
    bad = next;
    bad.plan.exposure_s = nan_d;
    CHECK(has(error_of([&] { io::write_calibration(dir, bad, true); }),
              "calibration.json (to be written): \"plan.exposure_s\" must be a positive finite "
              "number [s], got NaN"));
    bad = next;
    bad.paper.phase_polynomial = {};
    CHECK(has(error_of([&] { io::write_calibration(dir, bad, true); }),
              "\"paper.polynomial_degree\" must be an integer from 0 to 64, got -1"));

    // A write that fails half way (the file system refuses a file larger
    // than a limit: the phase polynomial, after two smaller files) leaves
    // the old folder as it was, and no staging folder.
    {
        std::signal(SIGXFSZ, SIG_IGN);
        rlimit saved{};
        REQUIRE(getrlimit(RLIMIT_FSIZE, &saved) == 0);
        rlimit small = saved;
        small.rlim_cur = 400; // the 5 x 4 maps fit, the 6 x 5 x 4 polynomial does not
        REQUIRE(setrlimit(RLIMIT_FSIZE, &small) == 0);
        const std::string e = error_of([&] { io::write_calibration(dir, next, true); });
        REQUIRE(setrlimit(RLIMIT_FSIZE, &saved) == 0);
        std::signal(SIGXFSZ, SIG_DFL);
        CHECK(has(e, "phase_polynomial.npy: write failed"));
    }
    CHECK(entries(tmp.path()) == std::vector<std::string>{"cal"});
    CHECK(slurp(dir / io::calibration_file) == old_json);
    CHECK(io::read_calibration(dir).created_utc == old.created_utc);

    // With overwrite, the new folder replaces the old one completely (a paper
    // calibration by a rig_model one: its paper files are gone).
    auto rig = sample(dtof::calibration_method::rig_model);
    io::write_calibration(dir, rig, true);
    CHECK(entries(dir) == std::vector<std::string>{"calibration.json", "fixed_pattern_rad.npy",
                                                   "residual_rms_e.npy"});
    CHECK(io::read_calibration(dir).method == dtof::calibration_method::rig_model);

    // A folder of another kind is never replaced.
    fs::create_directories(tmp / "other");
    spit(tmp / "other" / "meta.json", "{}");
    CHECK(has(error_of([&] { io::write_calibration(tmp / "other", rig, true); }),
              "refusing to replace it: not a calibration folder (it has no calibration.json)"));
    CHECK(slurp(tmp / "other" / "meta.json") == "{}");
}

TEST_CASE("calibration folder: describe_calibration says what was fitted") {
    const auto rig = io::describe_calibration(sample(dtof::calibration_method::rig_model));
    CHECK(has(rig, "calibration: method rig_model, created 2026-12-15T08:00:00Z"));
    CHECK(has(rig, "plan: 5 x 4 pixels, layout \"sequential\", f_g = 30000000 Hz, T = 0.0015 s"));
    CHECK(has(rig, "3 subframes"));
    CHECK(has(rig, "n=2 (0.3, -0.6667 rad)"));
    CHECK(has(rig, "+3.33e-06 (+3.333 ppm) relative to the programmed 0.0015 s"));
    CHECK(has(rig, "1 of 20 pixels NaN"));
    CHECK(has(rig, "reference leak (static offset, per unit homodyne magnitude): n=1 (6.667e-06, "
                   "0.25 rad) n=2 (1e-06, -0.1429 rad)"));
    CHECK(has(rig, "sweep: 6 steps, 3 distinct phase offsets, 2 distinct frequency offsets"));
    CHECK(has(rig, "residuals: RMS 17.25 e- over 12345678901 readings of 19 pixels"));
    CHECK(has(rig, "velocity 0.03194 m/s calibrated")); // step 2's NaN left out
    CHECK(has(rig, "calibrated"));
    CHECK(has(rig, "uncalibrated"));
    CHECK(rig.find("phase polynomial") == std::string::npos);
    const auto paper = io::describe_calibration(sample(dtof::calibration_method::paper));
    CHECK(has(paper, "method paper"));
    CHECK(has(paper, "static offset tables: subframe 0 (4 entries over [0, 2 pi)) subframe 2 (1 "
                     "entries"));
    CHECK(has(paper, "phase polynomial: degree 5"));
    CHECK(has(paper, "Doppler gain (true / measured velocity): 1.33333 .. 1.33333; 1 pixels NaN"));
    // The short form leaves the tables out.
    const auto brief = io::describe_calibration(sample(dtof::calibration_method::rig_model), false);
    CHECK(brief.size() < rig.size());
    CHECK(brief.find("step ") == std::string::npos);
}
