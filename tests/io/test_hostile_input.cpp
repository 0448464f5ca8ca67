// Hostile capture and result folders: each input here once crashed a reader,
// overflowed, read out of bounds, was accepted although it is wrong, or got a
// misleading message. Each now gets a clear error naming the problem (or,
// for a value that is fine after all, loads). The fuzzers in tests/fuzz keep
// looking for more; what they find is added here.
#include <doctest/doctest.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <dtof/io/capture.hpp>
#include <dtof/io/result.hpp>

#include "temp_dir.hpp"

namespace io = dtof::io;
namespace fs = std::filesystem;
using dtof_test::slurp;
using dtof_test::spit;
using dtof_test::temp_dir;
using nlohmann::json;

namespace {

std::string error_of(auto&& f) {
    try {
        f();
    } catch (const dtof::io_error& e) {
        return e.what();
    }
    return "(no error)";
}

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

/// A 4 x 2 sequential capture of two subframes, float32 raw.
dtof::capture small_capture() {
    dtof::capture c;
    auto& m = c.meta;
    m.width = 4;
    m.height = 2;
    m.exposure_s = 1e-3;
    m.illumination_hz = 30e6;
    m.layout = "sequential";
    m.subframes = {{30001e3, 0.0, 0.0, 0}, {30e6, 0.0, 0.001, 1}};
    c.raw.planes = 2;
    c.raw.height = 2;
    c.raw.width = 4;
    c.raw.pixels.assign(16, 5.0f);
    return c;
}

/// A capture folder whose meta.json text is replaced by `edit` of the good text.
void write_folder(const fs::path& dir, const std::function<std::string(std::string)>& edit) {
    fs::remove_all(dir);
    io::write_capture(dir, small_capture());
    spit(dir / "meta.json", edit(slurp(dir / "meta.json")));
}

/// meta.json text with the value of `key` replaced by `literal` (raw JSON text).
std::string replace_value(std::string text, const std::string& key, const std::string& literal) {
    json j = json::parse(text);
    j[key] = "@VALUE@";
    text = j.dump(1);
    const std::string marker = "\"@VALUE@\"";
    return text.replace(text.find(marker), marker.size(), literal);
}

std::string nested_array(std::size_t depth) {
    return std::string(depth, '[') + std::string(depth, ']');
}

/// Every way a folder is read reports `expected`.
void check_every_reader(const fs::path& dir, const std::string& expected) {
    const std::string e = error_of([&] { io::read_capture(dir); });
    CHECK_MESSAGE(contains(e, expected), e);
    CHECK_MESSAGE(contains(e, "meta.json"), e);
    CHECK_MESSAGE(contains(error_of([&] { io::read_capture_meta(dir); }), expected), expected);
    CHECK_MESSAGE(contains(error_of([&] { io::check_capture(dir); }), expected), expected);
    const auto problems = io::validate_capture(dir);
    REQUIRE_MESSAGE(problems.size() == 1, (problems.empty() ? "(none)" : problems.back()));
    CHECK_MESSAGE(contains(problems[0], expected), problems[0]);
}

} // namespace

TEST_CASE("hostile meta.json: deep nesting is refused before anything recurses over it") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    // A wrong-typed value: its message once rendered it recursively (brief).
    for (const std::size_t depth : {std::size_t{10'000}, std::size_t{100'000}}) {
        CAPTURE(depth);
        write_folder(dir, [&](std::string t) {
            return replace_value(std::move(t), "version", nested_array(depth));
        });
        check_every_reader(dir, "\"version\" nests arrays and objects deeper than 64 levels (line");
        fs::remove_all(dir);
    }
    // An unknown top-level key: it was copied recursively into `extra`.
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "x_notes", nested_array(100'000));
    });
    check_every_reader(dir, "\"x_notes\" nests arrays and objects deeper than 64 levels");
    json extra;
    CHECK(contains(error_of([&] { io::read_capture(dir, &extra); }), "deeper than 64 levels"));
    fs::remove_all(dir);
    // Objects count as well as arrays, and so does the document itself.
    write_folder(dir, [&](std::string t) {
        std::string deep;
        for (int i = 0; i < 5000; ++i)
            deep += "{\"a\":";
        deep += "1" + std::string(5000, '}');
        return replace_value(std::move(t), "camera", deep);
    });
    check_every_reader(dir, "\"camera\" nests arrays and objects deeper than 64 levels");
    fs::remove_all(dir);
}

TEST_CASE("hostile meta.json: nesting up to the limit is kept, one more level is refused") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    // The document is level 1, so 63 arrays inside it make 64 levels.
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "x_deep", nested_array(63));
    });
    json extra;
    REQUIRE(io::validate_capture(dir).empty());
    (void)io::read_capture(dir, &extra);
    CHECK(extra["x_deep"].dump() == nested_array(63));
    // A wrong-typed value nested to the limit gets a short rendering.
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "version", nested_array(63));
    });
    const auto e = error_of([&] { io::read_capture(dir); });
    CHECK_MESSAGE(contains(e, "\"version\" must be the integer 1, got an array " +
                                  std::string(45, '[') + "..."),
                  e);
    fs::remove_all(dir);
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "x_deep", nested_array(64));
    });
    check_every_reader(dir, "\"x_deep\" nests arrays and objects deeper than 64 levels");

    // A parsed document built by a program is held to the same limit.
    const json doc = json::parse(nested_array(1000));
    json obj = json::parse(io::capture_meta_to_json(small_capture().meta).dump());
    obj["x"] = doc;
    io::problem_list p("(in memory)", false);
    CHECK(contains(error_of([&] { (void)io::parse_capture_meta(obj, p); }),
                   "nests arrays and objects deeper than 64 levels"));
}

TEST_CASE("hostile meta.json: a number ending in its exponent marker is not read past") {
    // 309 nines overflow a double; the scan of the exponent once read the
    // byte after the token. The buffer holds exactly the text, so a read past
    // it is a heap overflow under AddressSanitizer.
    for (const std::string tail : {"e", "E", "e+", "e-"}) {
        CAPTURE(tail);
        const std::string text = "{\"exposure_s\": " + std::string(309, '9') + tail;
        const std::vector<char> exact(text.begin(), text.end());
        const auto bad =
            io::detail::find_nonfinite_literal(std::string_view(exact.data(), exact.size()));
        REQUIRE(bad);
        CHECK(bad->key == "exposure_s");
        CHECK(bad->token == std::string(309, '9') + tail);
    }
    // An exponent too large for any integer type once overflowed the sum of
    // digit count and exponent (UndefinedBehaviorSanitizer).
    const std::string huge = std::string(309, '9') + "e9223372036854775807";
    const auto bad = io::detail::find_nonfinite_literal("{\"exposure_s\": " + huge + "}");
    REQUIRE(bad);
    CHECK(bad->token == huge);

    temp_dir tmp;
    const auto dir = tmp / "cap";
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "exposure_s", std::string(309, '9') + "e");
    });
    check_every_reader(dir, "\"exposure_s\" is " + std::string(309, '9') + "e (line");
}

TEST_CASE("hostile meta.json: a number too close to zero reads as zero, not as non-finite") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    // It was called "non-finite"; like every JSON reader, dtof reads it as 0.
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "reference_time_s", "1e-99999999999999999999");
    });
    CHECK(io::validate_capture(dir).empty());
    CHECK(io::read_capture(dir).meta.reference_time_s == 0.0);
    for (const char* tiny : {"1e-400", "-0.000001e-99999999999999999999999", "0.0001e-320"}) {
        CAPTURE(tiny);
        write_folder(dir, [&](std::string t) {
            return replace_value(std::move(t), "reference_time_s", tiny);
        });
        CHECK(io::validate_capture(dir).empty());
        CHECK(std::fabs(io::read_capture(dir).meta.reference_time_s) < 1e-300);
    }
    // Where zero is not allowed, the message says it is zero.
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "exposure_s", "1e-99999999999999999999");
    });
    check_every_reader(dir, "\"exposure_s\" must be a positive finite number [s], got 0.0");
    // Overflow is still refused, whatever the spelling.
    for (const char* big : {"1e400", "0.001e99999999999999999999", "-12.5e308"}) {
        CAPTURE(big);
        write_folder(dir, [&](std::string t) {
            return replace_value(std::move(t), "reference_time_s", big);
        });
        check_every_reader(dir, std::string("\"reference_time_s\" is ") + big + " (line");
    }
}

TEST_CASE("hostile meta.json: file names with a NUL character are refused") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    // The file system reads a name up to its NUL: this once loaded raw.npy.
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "raw", "\"raw.npy\\u0000.txt\"");
    });
    check_every_reader(dir, "\"raw\" must not contain a NUL character (the file system would read "
                            "the name up to it), got \"raw.npy\\u0000.txt\"");
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "intensity", "\"raw.npy\\u0000\"");
    });
    check_every_reader(dir, "\"intensity\" must not contain a NUL character");
}

TEST_CASE("hostile meta.json: a gain or offset that makes every electron count infinite") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    auto u16_folder = [&](double gain, double offset) {
        auto m = small_capture().meta;
        m.gain_e_per_dn = 1.0;
        m.offset_dn = 0.0;
        io::write_capture_dn(dir, m, 2, std::vector<std::uint16_t>(16, 7), true);
        json j = json::parse(slurp(dir / "meta.json"));
        j["gain_e_per_dn"] = gain;
        j["offset_dn"] = offset;
        spit(dir / "meta.json", j.dump(1));
    };
    u16_folder(1.0, -1e300);
    check_every_reader(dir, "\"offset_dn\" is -1e+300: with \"gain_e_per_dn\" 1, electrons = "
                            "gain_e_per_dn * (dn - offset_dn) reach 1e+300 for a uint16 dn, "
                            "beyond the float32 range (3.4e+38)");
    u16_folder(1e300, 0.0);
    check_every_reader(dir, "\"gain_e_per_dn\" is 1e+300: with \"offset_dn\" 0");
    u16_folder(1e200, 1e200);
    check_every_reader(dir, "\"gain_e_per_dn\" is 1e+200");
    // Large but representable still loads, and every sample is finite.
    u16_folder(1e30, 1000.0);
    REQUIRE(io::validate_capture(dir).empty());
    const auto c = io::read_capture(dir);
    for (float e : c.raw.pixels)
        CHECK(std::isfinite(e));
}

TEST_CASE("hostile meta.json: \"intensity\" naming the raw file is refused as the writer does") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    for (const char* name : {"\"raw.npy\"", "\"./raw.npy\"", "\".//raw.npy\""}) {
        CAPTURE(name);
        write_folder(dir,
                     [&](std::string t) { return replace_value(std::move(t), "intensity", name); });
        check_every_reader(dir, "\"intensity\" names the same file as \"raw\"");
    }
    // The writer gives the same message.
    auto c = small_capture();
    c.meta.raw = "planes.npy";
    c.meta.intensity = "./planes.npy";
    c.intensity = c.raw;
    CHECK(contains(error_of([&] { io::write_capture(tmp / "other", c); }),
                   "\"intensity\" names the same file as \"raw\""));
    // A hard link is the same file under another name (found when the files are read).
    write_folder(dir, [&](std::string t) {
        return replace_value(std::move(t), "intensity", "\"intensity.npy\"");
    });
    fs::create_hard_link(dir / "raw.npy", dir / "intensity.npy");
    const std::string link = "\"intensity\" \"intensity.npy\" is the same file as raw.npy (a link)";
    CHECK(contains(error_of([&] { io::read_capture(dir); }), link));
    const auto problems = io::validate_capture(dir);
    REQUIRE(problems.size() == 1);
    CHECK(contains(problems[0], link));
}

TEST_CASE("hostile meta.json: the duplicate-plane check is linear in the subframes") {
    // 100,000 subframes once took seconds (every pair was compared).
    json doc = json::parse(io::capture_meta_to_json(small_capture().meta).dump());
    const json sub = doc["subframes"][0];
    json subs = json::array();
    constexpr int n = 100'000;
    for (int i = 0; i < n; ++i) {
        json s = sub;
        s["plane"] = i;
        subs.push_back(std::move(s));
    }
    subs.push_back(subs[n / 2]);
    doc["subframes"] = std::move(subs);
    io::problem_list p("(in memory)", true);
    const auto t0 = std::chrono::steady_clock::now();
    const auto m = io::parse_capture_meta(doc, p);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CHECK(m.subframes.size() == n + 1);
    REQUIRE(p.list().size() == 1);
    CHECK(contains(p.list()[0], "\"layout\" \"sequential\" rejects the capture: subframes 50000 "
                                "and 100000 both claim all samples of plane 50000"));
    if (!std::getenv("DTOF_SANITIZED")) CHECK_MESSAGE(seconds < 1.0, seconds);

    // Checkerboard: even and odd share a plane; a third on it clashes with the first it meets.
    json cb = json::parse(io::capture_meta_to_json(small_capture().meta).dump());
    cb["layout"] = "checkerboard";
    json s = cb["subframes"][0];
    auto at = [&](int plane, const char* px) {
        json x = s;
        x["plane"] = plane;
        x["pixels"] = px;
        return x;
    };
    cb["subframes"] = json::array(
        {at(0, "even"), at(0, "odd"), at(1, "odd"), at(0, "odd"), at(1, "even"), at(1, "all")});
    io::problem_list q("(in memory)", true);
    (void)io::parse_capture_meta(cb, q);
    // the layout's checks report the first clash they meet
    const auto& l = q.list();
    REQUIRE(l.size() == 1);
    CHECK(contains(l[0], "\"layout\" \"checkerboard\" rejects the capture: subframes 1 and 3 "
                         "both claim the odd pixels of plane 0"));
}

namespace {

/// A version 1.0 .npy preamble and header holding `dict`.
std::string npy_with_header(const std::string& dict) {
    const std::string h = dict + "\n";
    std::string out("\x93NUMPY\x01\x00", 8);
    out += static_cast<char>(h.size() & 0xff);
    out += static_cast<char>(h.size() >> 8);
    return out + h;
}

} // namespace

TEST_CASE("hostile .npy: an extent beside a zero one is checked like any other") {
    // (0, 2**64 - 1) was accepted while (2**64 - 1, 0) was refused.
    const std::size_t huge = std::numeric_limits<std::size_t>::max();
    CHECK(io::format_extents(std::vector<std::size_t>{0, huge}) == "(0, 18446744073709551615)");
    for (const auto& shape : {std::vector<std::size_t>{0, huge}, std::vector<std::size_t>{huge, 0},
                              std::vector<std::size_t>{3, 0, huge / 2}}) {
        const std::string text = io::format_extents(shape);
        CAPTURE(text);
        const std::string head =
            npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': " + text + ", }");
        const auto e = error_of([&] { (void)io::parse_npy_header(head, "x.npy"); });
        CHECK_MESSAGE(contains(e, "x.npy: shape " + text + " is too large"), e);
    }
    // Empty arrays with plausible extents still read.
    const std::vector<std::size_t> empty{0, 1000};
    CHECK(io::parse_npy_header(io::npy_header_bytes(io::npy_dtype::f4, empty), "x.npy").shape ==
          empty);
}

TEST_CASE("hostile result folder: a deeply nested result.json is refused") {
    temp_dir tmp;
    const auto dir = tmp / "result";
    io::result_maps maps;
    maps.velocity_mps = dtof::image_buffer<float>(2, 2, 0.5f);
    maps.depth_m = dtof::image_buffer<float>(2, 2, 1.0f);
    maps.amplitude = dtof::image_buffer<float>(2, 2, 100.0f);
    io::write_result(dir, maps, json{{"plan", "test"}});
    REQUIRE(io::read_result(dir).info["plan"] == "test");
    spit(dir / "result.json", "{\"plan\": " + nested_array(100'000) + "}");
    const auto e = error_of([&] { (void)io::read_result(dir); });
    CHECK_MESSAGE(contains(e, "result.json: \"plan\" nests arrays and objects deeper than 64"), e);
}
