// Capture folders: round trips, a folder NumPy and json wrote, and a table of
// malformed folders, each built from a good one and giving its own error.
#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <dtof/io/capture.hpp>

#include "../../examples/mosaic2x2.hpp"
#include "temp_dir.hpp"

namespace io = dtof::io;
namespace fs = std::filesystem;
using dtof_test::slurp;
using dtof_test::spit;
using dtof_test::temp_dir;
using nlohmann::json;

namespace {

const fs::path data_dir = DTOF_TEST_DATA_DIR;

std::string error_of(auto&& f) {
    try {
        f();
    } catch (const dtof::io_error& e) {
        return e.what();
    }
    return "(no error)";
}

/// A 6 x 4 sequential capture of three subframes: heterodyne, then two homodyne.
dtof::capture good_capture() {
    dtof::capture c;
    auto& m = c.meta;
    m.width = 6;
    m.height = 4;
    m.exposure_s = 1.5e-3;
    m.illumination_hz = 30e6;
    m.layout = "sequential";
    m.reference_time_s = 0.003;
    m.subframes = {{30000666.666666668, 0.0, 0.0, 0},
                   {30e6, 0.0, 0.003, 1},
                   {30e6, 1.5707963267948966, 0.006, 2}};
    m.camera = dtof::pinhole{140.0, 2.5, 1.5};
    m.full_well_e = 20000.0;
    c.raw.planes = 3;
    c.raw.height = 4;
    c.raw.width = 6;
    for (int p = 0; p < 3; ++p)
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 6; ++x)
                c.raw.pixels.push_back(100.0f * p + 10.0f * y + x - 7.25f);
    return c;
}

json read_json(const fs::path& p) {
    return json::parse(slurp(p));
}
void write_json(const fs::path& p, const json& j) {
    spit(p, j.dump(2));
}

void edit_meta(const fs::path& dir, const std::function<void(json&)>& f) {
    json j = read_json(dir / "meta.json");
    f(j);
    write_json(dir / "meta.json", j);
}

/// Replaces a JSON value by a bare literal (NaN, Infinity, 1e999) in meta.json.
void put_literal(const fs::path& dir, const std::function<void(json&)>& mark,
                 const std::string& literal) {
    json j = read_json(dir / "meta.json");
    mark(j);
    std::string text = j.dump(2);
    const std::string marker = "\"@LITERAL@\"";
    text.replace(text.find(marker), marker.size(), literal);
    spit(dir / "meta.json", text);
}

} // namespace

TEST_CASE("capture: write then read returns the same capture, unknown keys kept") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    auto c = good_capture();
    c.meta.illumination_harmonics = {{1.0, 0.0}, {0.25, -0.5}};
    c.meta.sensor_harmonics = {{1.0, 0.0}, {0.0, 0.0}, {0.1, 3.0}};
    c.intensity = c.raw;
    for (auto& v : c.intensity.pixels)
        v = 2.0f * std::fabs(v) + 50.0f;
    dtof::io::capture_truth truth;
    truth.velocity_mps = dtof::image_buffer<float>(6, 4, 0.5f);
    truth.velocity_mps[3] = std::numeric_limits<float>::quiet_NaN();
    truth.depth_m = dtof::image_buffer<float>(6, 4, 1.25f);
    io::write_capture(dir, c, &truth, false, json{{"operator", "bench"}, {"width", 999}});

    json extra;
    const auto back = io::read_capture(dir, &extra);
    const auto& m = back.meta;
    CHECK(m.width == 6);
    CHECK(m.height == 4);
    CHECK(m.exposure_s == 1.5e-3);
    CHECK(m.illumination_hz == 30e6);
    CHECK(m.illumination_harmonics == c.meta.illumination_harmonics);
    CHECK(m.sensor_harmonics == c.meta.sensor_harmonics);
    CHECK(m.layout == "sequential");
    CHECK(m.reference_time_s == 0.003);
    CHECK(m.subframes == c.meta.subframes); // doubles survive the text exactly
    CHECK(m.subframes[0].sensor_frequency_hz == 30000666.666666668);
    REQUIRE(m.camera);
    CHECK(*m.camera == dtof::pinhole{140.0, 2.5, 1.5});
    CHECK_FALSE(m.registration);
    CHECK(m.raw == "raw.npy");
    CHECK(m.intensity == std::optional<std::string>("intensity.npy"));
    CHECK(m.full_well_e == std::optional<double>(20000.0));
    CHECK(back.raw.planes == 3);
    CHECK(back.raw.height == 4);
    CHECK(back.raw.width == 6);
    CHECK(back.raw.pixels == c.raw.pixels);
    CHECK(back.raw.plane(2)[5] == 200.0f + 5.0f - 7.25f);
    CHECK(back.intensity.pixels == c.intensity.pixels);
    // Unknown keys come back; a known key in extra does not override the meta.
    CHECK(extra == json{{"operator", "bench"}});
    CHECK(read_json(dir / "meta.json")["width"] == 6);

    const auto t = io::read_capture_truth(dir);
    REQUIRE(t);
    CHECK(t->width() == 6);
    CHECK(t->height() == 4);
    CHECK(std::isnan(t->velocity_mps[3]));
    CHECK(t->velocity_mps[4] == 0.5f);
    CHECK(t->depth_m == truth.depth_m);
    CHECK(t->amplitude.empty()); // not written
    CHECK_FALSE(fs::exists(dir / "truth_amplitude.npy"));
    CHECK(io::validate_capture(dir).empty());
}

TEST_CASE("capture: the truth's unsteady pixels round trip, and a bad file is named") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    const auto c = good_capture();
    io::capture_truth truth;
    truth.velocity_mps = dtof::image_buffer<float>(6, 4, 0.5f);
    truth.unsteady = dtof::image_buffer<std::uint8_t>(6, 4, std::uint8_t{0});
    truth.unsteady.pixels[7] = truth.unsteady.pixels[8] = 1;
    io::write_capture(dir, c, &truth);
    const auto t = io::read_capture_truth(dir);
    REQUIRE(t);
    CHECK(t->unsteady.pixels == truth.unsteady.pixels);
    CHECK(t->is_unsteady(7));
    CHECK_FALSE(t->is_unsteady(6));
    CHECK(io::validate_capture(dir).empty());
    // As NumPy would write it: |u1 [4, 6].
    const std::string header = slurp(dir / "truth_unsteady.npy").substr(0, 128);
    CHECK(header.find("'descr': '|u1'") != std::string::npos);
    CHECK(header.find("'shape': (4, 6)") != std::string::npos);

    // Without the file (an older folder): no pixel is unsteady.
    fs::remove(dir / "truth_unsteady.npy");
    CHECK(io::read_capture_truth(dir)->unsteady.empty());

    // A value other than 0 or 1 is refused with the file and pixel named.
    const std::vector<std::size_t> hw{4, 6};
    std::vector<std::uint8_t> bad(24, 0);
    bad[5] = 2;
    io::write_npy(dir / "truth_unsteady.npy", hw, bad);
    const std::string e = error_of([&] { (void)io::read_capture_truth(dir); });
    CHECK(e.find("truth_unsteady.npy: value 2 at pixel 5") != std::string::npos);
    // float32 instead of uint8: validation names the dtype.
    io::write_npy(dir / "truth_unsteady.npy", hw, std::vector<float>(24, 0.0f));
    const auto problems = io::validate_capture(dir);
    REQUIRE(problems.size() == 1);
    CHECK(problems[0].find("truth_unsteady.npy: dtype '<f4', expected '|u1'") != std::string::npos);

    // The object map and its names round trip; one without the other is named.
    io::capture_truth named = truth;
    named.objects = {"plate", "wall"};
    named.object = dtof::image_buffer<std::uint8_t>(6, 4, std::uint8_t{2});
    named.object.pixels[0] = 0;
    named.object.pixels[1] = 1;
    io::write_capture(tmp / "named", c, &named);
    const auto n = io::read_capture_truth(tmp / "named");
    REQUIRE(n);
    CHECK(n->objects == named.objects);
    CHECK(n->object.pixels == named.object.pixels);
    CHECK(io::validate_capture(tmp / "named").empty());
    fs::remove(tmp / "named" / "truth_objects.json");
    CHECK(error_of([&] {
              (void)io::read_capture_truth(tmp / "named");
          }).find("truth_objects.json: missing") != std::string::npos);
    CHECK(io::validate_capture(tmp / "named").size() == 1);
    named.object.pixels[3] = 3; // only two names
    CHECK(error_of([&] {
              io::write_capture(tmp / "named3", c, &named);
          }).find("object map holds 3 but names 2 objects") != std::string::npos);

    // The writer refuses a mask of another size.
    io::capture_truth wrong = truth;
    wrong.unsteady = dtof::image_buffer<std::uint8_t>(5, 4, std::uint8_t{0});
    CHECK(error_of([&] {
              io::write_capture(tmp / "other", c, &wrong);
          }).find("truth unsteady is 5 x 4") != std::string::npos);
    CHECK_FALSE(fs::exists(tmp / "other"));
}

TEST_CASE("capture: the other layouts round trip") {
    temp_dir tmp;
    auto c = good_capture();
    SUBCASE("checkerboard: two subframes share a plane") {
        c.meta.layout = "checkerboard";
        c.meta.subframes = {{30000666.666666668, 0.0, 0.0, 0, dtof::pixel_set::even},
                            {30e6, 0.0, 0.0, 0, dtof::pixel_set::odd},
                            {30e6, 1.5707963267948966, 0.003, 1, dtof::pixel_set::even},
                            {30e6, 3.14159, 0.003, 1, dtof::pixel_set::odd}};
        c.raw.planes = 2;
        c.raw.pixels.resize(2 * 24);
    }
    SUBCASE("dual sensor with registration") {
        c.meta.layout = "dual_sensor";
        c.meta.subframes[1].sensor = 1;
        c.meta.subframes[2].sensor = 1;
        c.meta.registration = dtof::affine2{{1.0, 0.01, -2.5, -0.01, 1.0, 0.75}};
    }
    SUBCASE("a registered layout keeps its layout parameters") {
        dtof::layout_registry::global().add<mosaic2x2>(mosaic2x2{}, true);
        c.meta.layout = "mosaic2x2";
        for (int j = 0; j < 3; ++j) {
            c.meta.subframes[std::size_t(j)].plane = 0;
            c.meta.subframes[std::size_t(j)].layout_params.set("cell", 2.0 - j);
        }
        c.raw.planes = 1;
        c.raw.pixels.resize(24);
    }
    io::write_capture(tmp / "c", c);
    const auto back = io::read_capture(tmp / "c");
    if (c.meta.layout == "mosaic2x2") {
        const json doc = json::parse(slurp(tmp / "c" / "meta.json"));
        CHECK(doc["subframes"][0]["layout_parameters"] == json{{"cell", 2.0}});
        CHECK_FALSE(doc["subframes"][0].contains("pixels"));
        // the mosaic refuses, by key, what it does not know
        json bad = doc;
        bad["subframes"][1]["layout_parameters"]["cel"] = 1;
        spit(tmp / "c" / "meta.json", bad.dump());
        CHECK(error_of([&] { (void)io::read_capture(tmp / "c"); })
                  .find("\"layout\" \"mosaic2x2\" rejects the capture: "
                        "subframes[1].layout_parameters has \"cel\"") != std::string::npos);
        bad = doc;
        bad["subframes"][1]["layout_parameters"]["cell"] = json::array({1});
        spit(tmp / "c" / "meta.json", bad.dump());
        CHECK(error_of([&] {
                  (void)io::read_capture(tmp / "c");
              }).find("\"subframes[1].layout_parameters.cell\" must be a number or a string") !=
              std::string::npos);
        spit(tmp / "c" / "meta.json", doc.dump());
    }
    CHECK(back.meta.layout == c.meta.layout);
    CHECK(back.meta.subframes == c.meta.subframes);
    CHECK(back.meta.registration == c.meta.registration);
    CHECK(back.raw.pixels == c.raw.pixels);
    CHECK(io::validate_capture(tmp / "c").empty());
}

TEST_CASE("capture: a folder written by json and NumPy alone (uint16 raw)") {
    const auto dir = data_dir / "capture_u16";
    json extra;
    const auto c = io::read_capture(dir, &extra);
    CHECK(c.meta.width == 4);
    CHECK(c.meta.height == 2);
    CHECK(c.meta.exposure_s == 0.0015);
    CHECK(c.meta.illumination_hz == 30000000.0);
    CHECK(c.meta.illumination_harmonics == std::vector<dtof::harmonic>{{1.0, 0.0}}); // default
    REQUIRE(c.meta.subframes.size() == 3);
    CHECK(c.meta.subframes[0].sensor_frequency_hz ==
          30000666.666666664); // Python's repr of 45001 / 0.0015
    CHECK(c.meta.subframes[2].phase_rad == 1.5707963267948966);
    CHECK(c.meta.subframes[1].start_s == 0.003);
    CHECK(c.meta.gain_e_per_dn == std::optional<double>(2.0));
    CHECK(c.meta.offset_dn == std::optional<double>(100.0));
    CHECK(c.meta.camera->focal_px == 3.5);
    CHECK(extra == json{{"operator", {{"tool", "numpy"}, {"run", 7}}}});
    REQUIRE(c.raw.pixels.size() == 24);
    CHECK(c.raw.planes == 3);
    // dn = 100 + 10 i (i the flat index), electrons = 2 (dn - 100); the last dn is 0.
    CHECK(c.raw.pixels[0] == 0.0f);
    CHECK(c.raw.pixels[1] == 20.0f);
    CHECK(c.raw.plane(1)[2] == 200.0f);
    CHECK(c.raw.plane(2)[1 * 4 + 2] == 440.0f);
    CHECK(c.raw.plane(2)[1 * 4 + 3] == -200.0f);
    CHECK_FALSE(io::read_capture_truth(dir));

    // Rewritten, the unknown key survives and the data is now float32 electrons.
    temp_dir tmp;
    io::write_capture(tmp / "copy", c, nullptr, false, extra);
    CHECK(read_json(tmp / "copy" / "meta.json")["operator"]["tool"] == "numpy");
    CHECK(io::read_npy_header(tmp / "copy" / "raw.npy").dtype == io::npy_dtype::f4);
    CHECK(io::read_capture(tmp / "copy").raw.pixels == c.raw.pixels);

    const std::string text = io::describe(c.meta);
    CHECK(text.find("4 x 2 pixels, layout \"sequential\", 3 subframes on 3 planes") !=
          std::string::npos);
    CHECK(text.find("f_g T = 45000.000000") != std::string::npos);
    CHECK(text.find("electrons = 2 * (dn - 100)") != std::string::npos);
    CHECK(text.find("1.0000") != std::string::npos); // heterodyne subframe: f T - k = 1
}

TEST_CASE("capture: uint16 digital numbers written by write_capture_dn") {
    temp_dir tmp;
    auto m = good_capture().meta;
    m.gain_e_per_dn = 0.5;
    m.offset_dn = 1000.0;
    std::vector<std::uint16_t> dn(3 * 24);
    for (std::size_t i = 0; i < dn.size(); ++i)
        dn[i] = static_cast<std::uint16_t>(990 + 3 * i);
    io::write_capture_dn(tmp / "dn", m, 3, dn);
    CHECK(io::read_npy_header(tmp / "dn" / "raw.npy").dtype == io::npy_dtype::u2);
    const auto c = io::read_capture(tmp / "dn");
    CHECK(c.raw.pixels[0] == -5.0f);   // 0.5 (990 - 1000)
    CHECK(c.raw.pixels[71] == 101.5f); // 0.5 (990 + 3 * 71 - 1000)
    m.gain_e_per_dn.reset();
    CHECK(error_of([&] { io::write_capture_dn(tmp / "dn2", m, 3, dn); }).find("gain_e_per_dn") !=
          std::string::npos);
    CHECK_FALSE(fs::exists(tmp / "dn2"));
}

TEST_CASE("capture: malformed folders, each with its own error") {
    struct bad_case {
        const char* name;
        std::function<void(const fs::path&)> spoil;
        const char* expected;
    };
    auto meta = [](std::function<void(json&)> f) {
        return [f](const fs::path& d) { edit_meta(d, f); };
    };
    auto u16_raw = [](const fs::path& d) {
        io::write_npy(d / "raw.npy", {3, 4, 6}, std::vector<std::uint16_t>(72, 7));
    };
    const bad_case cases[] = {
        {"missing width", meta([](json& j) { j.erase("width"); }),
         "\"width\" is missing (expected a positive integer [pixels])"},
        {"width is a string", meta([](json& j) { j["width"] = "6"; }),
         "\"width\" must be a positive integer [pixels], got a string \"6\""},
        {"width is fractional", meta([](json& j) { j["width"] = 6.5; }),
         "\"width\" must be a positive integer [pixels], got a number 6.5"},
        {"width disagrees with raw", meta([](json& j) { j["width"] = 7; }),
         "has width 6 (axis 2) but meta.json \"width\" is 7"},
        {"height disagrees with raw", meta([](json& j) { j["height"] = 3; }),
         "has height 4 (axis 1) but meta.json \"height\" is 3"},
        {"zero height", meta([](json& j) { j["height"] = 0; }),
         "\"height\" must be a positive integer"},
        {"negative exposure", meta([](json& j) { j["exposure_s"] = -0.0015; }),
         "\"exposure_s\" must be a positive finite number [s], got -0.0015"},
        {"exposure is text", meta([](json& j) { j["exposure_s"] = "1.5 ms"; }),
         "\"exposure_s\" must be a positive finite number [s], got a string"},
        {"NaN exposure",
         [](const fs::path& d) {
             put_literal(
                 d, [](json& j) { j["exposure_s"] = "@LITERAL@"; }, "NaN");
         },
         "\"exposure_s\" is NaN (line "},
        {"Infinity in a subframe",
         [](const fs::path& d) {
             put_literal(
                 d, [](json& j) { j["subframes"][1]["phase_rad"] = "@LITERAL@"; }, "-Infinity");
         },
         "\"subframes[1].phase_rad\" is -Infinity"},
        {"overflowing number",
         [](const fs::path& d) {
             put_literal(
                 d, [](json& j) { j["illumination"]["frequency_hz"] = "@LITERAL@"; }, "1e999");
         },
         "\"illumination.frequency_hz\" is 1e999"},
        {"version 2", meta([](json& j) { j["version"] = 2; }),
         "\"version\" is 2: unsupported capture format version (this reader reads version 1)"},
        {"wrong format", meta([](json& j) { j["format"] = "tof-capture"; }),
         "\"format\" must be \"dtof-capture\", got \"tof-capture\""},
        {"plane out of range", meta([](json& j) { j["subframes"][2]["plane"] = 5; }),
         "\"subframes[2].plane\" 5 is out of range: raw.npy has 3 planes"},
        {"negative plane", meta([](json& j) { j["subframes"][0]["plane"] = -1; }),
         "\"subframes[0].plane\" must be a non-negative integer"},
        {"plane used twice", meta([](json& j) { j["subframes"][1]["plane"] = 0; }),
         "\"layout\" \"sequential\" rejects the capture: subframes 0 and 1 both claim all samples "
         "of "
         "plane 0"},
        {"unknown pixels value", meta([](json& j) { j["subframes"][0]["pixels"] = "diagonal"; }),
         "\"subframes[0].pixels\" must be \"all\", \"even\" or \"odd\", got \"diagonal\""},
        {"parity in a sequential layout",
         meta([](json& j) { j["subframes"][0]["pixels"] = "even"; }),
         "\"layout\" \"sequential\" rejects the capture: subframe 0 has \"pixels\": \"even\"; this "
         "layout measures all pixels of a plane"},
        {"checkerboard without pixels", meta([](json& j) { j["layout"] = "checkerboard"; }),
         "\"layout\" \"checkerboard\" rejects the capture: subframe 0 has no \"pixels\": \"even\" "
         "or "
         "\"odd\""},
        {"dual sensor without registration", meta([](json& j) {
             j["layout"] = "dual_sensor";
             j["subframes"][1]["sensor"] = 1;
         }),
         "\"layout\" \"dual_sensor\" rejects the capture: a subframe is on sensor 1 but the "
         "capture has no \"registration\""},
        {"registration 2x2", meta([](json& j) {
             j["layout"] = "dual_sensor";
             j["registration"] = json::array({json::array({1, 0}), json::array({0, 1})});
         }),
         "\"registration\" must be a 2x3 array"},
        {"sensor 2", meta([](json& j) { j["subframes"][0]["sensor"] = 2; }),
         "\"subframes[0].sensor\" must be 0 or 1, got 2"},
        {"sensor 1 in a sequential layout", meta([](json& j) { j["subframes"][1]["sensor"] = 1; }),
         "\"layout\" \"sequential\" rejects the capture: subframe 1 has \"sensor\": 1; only the "
         "dual_sensor layout has a sensor 1"},
        {"subframe without start", meta([](json& j) { j["subframes"][1].erase("start_s"); }),
         "\"subframes[1].start_s\" is missing"},
        {"no subframes", meta([](json& j) { j["subframes"] = json::array(); }),
         "\"subframes\" must be a non-empty array of subframe objects"},
        {"harmonic not a pair",
         meta([](json& j) { j["illumination"]["harmonics"] = json::array({json::array({1.0})}); }),
         "\"illumination.harmonics[0]\" must be an [amplitude, phase_rad] pair"},
        {"negative harmonic amplitude", meta([](json& j) {
             j["sensor_harmonics"] = json::array({json::array({-1.0, 0.0})});
         }),
         "\"sensor_harmonics[0][0]\" must be a non-negative finite amplitude"},
        {"illumination not an object", meta([](json& j) { j["illumination"] = 30e6; }),
         "\"illumination\" must be an object with \"frequency_hz\""},
        {"camera focal negative", meta([](json& j) { j["camera"]["focal_px"] = -1.0; }),
         "\"camera.focal_px\" must be a positive finite number [pixels]"},
        {"raw outside the folder", meta([](json& j) { j["raw"] = "../raw.npy"; }),
         "\"raw\" must name a file inside the capture folder, got \"../raw.npy\""},
        {"uint16 raw without gain", u16_raw, "\"gain_e_per_dn\" is missing: raw.npy holds uint16"},
        {"uint16 raw without offset",
         [&](const fs::path& d) {
             u16_raw(d);
             edit_meta(d, [](json& j) { j["gain_e_per_dn"] = 2.0; });
         },
         "\"offset_dn\" is missing"},
        {"raw missing", [](const fs::path& d) { fs::remove(d / "raw.npy"); },
         "raw.npy: file not found (named by meta.json \"raw\")"},
        {"raw truncated",
         [](const fs::path& d) {
             fs::resize_file(d / "raw.npy", fs::file_size(d / "raw.npy") - 5);
         },
         "truncated: shape (3, 4, 6) of <f4 needs 288 data bytes, the file has 283"},
        {"raw with trailing bytes",
         [](const fs::path& d) { spit(d / "raw.npy", slurp(d / "raw.npy") + "junk"); },
         "4 unexpected bytes after the data"},
        {"raw big-endian",
         [](const fs::path& d) {
             std::string b = slurp(d / "raw.npy");
             b.replace(b.find("'<f4'"), 5, "'>f4'");
             spit(d / "raw.npy", b);
         },
         "big-endian data ('>f4') is not supported"},
        {"raw Fortran order",
         [](const fs::path& d) {
             std::string b = slurp(d / "raw.npy");
             b.replace(b.find("False"), 5, "True ");
             spit(d / "raw.npy", b);
         },
         "fortran_order True is not supported"},
        {"raw is 2-D",
         [](const fs::path& d) {
             io::write_npy(d / "raw.npy", {4, 6}, std::vector<float>(24));
         },
         "shape (4, 6) is not (planes, height, width) = (*, 4, 6)"},
        {"raw is float64",
         [](const fs::path& d) {
             io::write_npy(d / "raw.npy", {3, 4, 6}, std::vector<double>(72));
         },
         "dtype '<f8' (float64) is not allowed: expected '<f4' electrons or '<u2' digital numbers"},
        {"raw not a .npy", [](const fs::path& d) { spit(d / "raw.npy", "1,2,3\n"); }, "bad magic"},
        {"intensity shape differs",
         [](const fs::path& d) {
             io::write_npy(d / "intensity.npy", {2, 4, 6}, std::vector<float>(48));
             edit_meta(d, [](json& j) { j["intensity"] = "intensity.npy"; });
         },
         "intensity.npy: shape (2, 4, 6) differs from raw.npy's (3, 4, 6)"},
        {"intensity as uint16",
         [](const fs::path& d) {
             io::write_npy(d / "intensity.npy", {3, 4, 6}, std::vector<std::uint16_t>(72));
             edit_meta(d, [](json& j) { j["intensity"] = "intensity.npy"; });
         },
         "dtype '<u2' (uint16) is not allowed: expected '<f4' electrons"},
        {"meta.json missing", [](const fs::path& d) { fs::remove(d / "meta.json"); },
         "meta.json: file not found"},
        {"meta.json not JSON",
         [](const fs::path& d) { spit(d / "meta.json", slurp(d / "meta.json").substr(0, 50)); },
         "not valid JSON"},
        {"meta.json an array", [](const fs::path& d) { spit(d / "meta.json", "[1, 2]"); },
         "the document must be a JSON object, got an array"},
        {"comments are not JSON",
         [](const fs::path& d) { spit(d / "meta.json", "// x\n" + slurp(d / "meta.json")); },
         "not valid JSON"},
    };
    static_assert(std::size(cases) >= 15);
    for (const auto& c : cases) {
        CAPTURE(c.name);
        temp_dir tmp;
        const auto dir = tmp / "cap";
        io::write_capture(dir, good_capture());
        REQUIRE(io::validate_capture(dir).empty());
        c.spoil(dir);
        const std::string e = error_of([&] { io::read_capture(dir); });
        CHECK_MESSAGE(e.find(c.expected) != std::string::npos, e);
        // The message names the file.
        CHECK_MESSAGE(
            (e.find("meta.json") != std::string::npos || e.find(".npy") != std::string::npos), e);
        // Validation reports the same problem (without reading the data).
        const auto problems = io::validate_capture(dir);
        bool found = false;
        for (const auto& p : problems)
            found = found || p.find(c.expected) != std::string::npos;
        CHECK_MESSAGE(found, (problems.empty() ? std::string("(none)") : problems.front()));
    }
}

TEST_CASE("capture: validation collects every problem") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    io::write_capture(dir, good_capture());
    edit_meta(dir, [](json& j) {
        j["exposure_s"] = 0;
        j["subframes"][0]["phase_rad"] = "zero";
        j["subframes"][2]["plane"] = 9;
        j.erase("layout");
    });
    const auto problems = io::validate_capture(dir);
    REQUIRE(problems.size() == 4);
    CHECK(problems[0].find("\"exposure_s\"") != std::string::npos);
    CHECK(problems[1].find("\"layout\" is missing") != std::string::npos);
    CHECK(problems[2].find("\"subframes[0].phase_rad\"") != std::string::npos);
    CHECK(problems[3].find("\"subframes[2].plane\" 9 is out of range") != std::string::npos);
    // read_capture and check_capture throw the first.
    CHECK(error_of([&] { io::read_capture(dir); }) == problems[0]);
    CHECK(error_of([&] { io::check_capture(dir); }) == problems[0]);

    // A bad "raw" name is one problem, not also a missing file.
    temp_dir tmp3;
    io::write_capture(tmp3 / "cap", good_capture());
    edit_meta(tmp3 / "cap", [](json& j) { j["raw"] = "/etc/raw.npy"; });
    const auto p3 = io::validate_capture(tmp3 / "cap");
    REQUIRE(p3.size() == 1);
    CHECK(p3[0].find("\"raw\" must name a file inside the capture folder") != std::string::npos);

    // Truth files of the wrong shape are validation problems too.
    temp_dir tmp2;
    io::write_capture(tmp2 / "cap", good_capture());
    io::write_npy(tmp2 / "cap" / "truth_depth.npy", {4, 5}, std::vector<float>(20));
    const auto p2 = io::validate_capture(tmp2 / "cap");
    REQUIRE(p2.size() == 1);
    CHECK(p2[0].find("truth_depth.npy: shape (4, 5), expected (4, 6)") != std::string::npos);
    CHECK(error_of([&] {
              io::read_capture_truth(tmp2 / "cap");
          }).find("shape (4, 5) where (4, 6) was expected") != std::string::npos);
}

TEST_CASE("capture: writing refuses captures a reader would reject") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    struct bad_write {
        const char* name;
        std::function<void(dtof::capture&)> spoil;
        const char* expected;
    };
    const bad_write cases[] = {
        {"NaN exposure", [](dtof::capture& c) { c.meta.exposure_s = std::nan(""); },
         "\"exposure_s\" must be a positive finite number [s], got NaN"},
        {"infinite phase", [](dtof::capture& c) { c.meta.subframes[1].phase_rad = INFINITY; },
         "\"subframes[1].phase_rad\" must be a finite number [rad], got inf"},
        {"raw too narrow", [](dtof::capture& c) { c.raw.width = 5; },
         "raw planes are 5 x 4 but meta width x height is 6 x 4"},
        {"raw too short", [](dtof::capture& c) { c.raw.pixels.pop_back(); }, "raw holds 71 values"},
        {"too few planes", [](dtof::capture& c) { c.raw.planes = 2; },
         "raw has 2 planes but the subframes use 3"},
        {"dual sensor without registration",
         [](dtof::capture& c) {
             c.meta.layout = "dual_sensor";
             c.meta.subframes[1].sensor = 1;
         },
         "the capture has no \"registration\""},
        {"unregistered layout", [](dtof::capture& c) { c.meta.layout = "mosaic3x3"; },
         "unknown sensor layout \"mosaic3x3\" (key \"layout\"); known: \"checkerboard\""},
        {"layout parameter a built-in layout does not take",
         [](dtof::capture& c) { c.meta.subframes[2].layout_params.set("cell", 1.0); },
         "\"layout\" \"sequential\" rejects the capture: takes no layout parameters, but "
         "subframes[2].layout_parameters has \"cell\""},
        {"intensity named, none given", [](dtof::capture& c) { c.meta.intensity = "i.npy"; },
         "no intensity planes"},
        {"empty layout", [](dtof::capture& c) { c.meta.layout = ""; },
         "\"layout\" must be a non-empty layout name"},
    };
    for (const auto& c : cases) {
        CAPTURE(c.name);
        auto cap = good_capture();
        c.spoil(cap);
        const std::string e = error_of([&] { io::write_capture(dir, cap); });
        CHECK_MESSAGE(e.find(c.expected) != std::string::npos, e);
        CHECK_FALSE(fs::exists(dir));
        CHECK(dtof_test::entries(tmp.path()).empty());
    }
    dtof::io::capture_truth t;
    t.depth_m = dtof::image_buffer<float>(6, 4);
    t.depth_m.pixels.resize(23);
    CHECK(error_of([&] {
              io::write_capture(dir, good_capture(), &t);
          }).find("truth depth has 23 values") != std::string::npos);
    CHECK_FALSE(fs::exists(dir));
}
