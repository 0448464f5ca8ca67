// Sequences through the dtof tool, as a user runs it: `dtof simulate --frames`
// writes a sequence folder, `dtof reconstruct` of it writes one result folder
// per frame and the velocity animation (an APNG of as many frames, at the
// sequence's rate), `dtof capture --frames` records one from the emulated
// generator and the simulated camera, and broken sequences or clashing
// options fail with one line naming the problem and no output.
#include <doctest/doctest.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "dtof/io/capture.hpp"
#include "dtof/io/result.hpp"
#include "dtof/io/sequence.hpp"

#include "tool_runner.hpp"

namespace fs = std::filesystem;
using namespace cli_test;

namespace {

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

std::uint32_t be32(const std::string& s, std::size_t at) {
    const auto* p = reinterpret_cast<const unsigned char*>(s.data() + at);
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
           std::uint32_t{p[3]};
}

/// The types of a PNG file's chunks, in order, and the file's acTL and first fcTL.
struct apng_summary {
    std::string types; // "IHDR acTL fcTL IDAT ..."
    std::uint32_t frames = 0;
    std::uint32_t delay_num = 0, delay_den = 0;
};

apng_summary summarise(const std::string& file) {
    apng_summary s;
    std::size_t at = 8;
    while (at + 12 <= file.size()) {
        const std::uint32_t n = be32(file, at);
        const std::string type = file.substr(at + 4, 4);
        s.types += type + " ";
        if (type == "acTL") s.frames = be32(file, at + 8);
        if (type == "fcTL" && s.delay_den == 0) {
            const auto* p = reinterpret_cast<const unsigned char*>(file.data() + at + 8 + 20);
            s.delay_num = (p[0] << 8) | p[1];
            s.delay_den = (p[2] << 8) | p[3];
        }
        at += 12 + n;
    }
    return s;
}

} // namespace

TEST_CASE("simulate --frames 3, then reconstruct the sequence: the frames, results and "
          "animation") {
    const fs::path seq = work_dir() / "sideways_seq";
    auto r = run_tool("simulate --scene target_sideways --preset pmd19k --supersampling 1 "
                      "--frames 3 --fps 15 --out " +
                      quoted(seq));
    REQUIRE(r.status == 0);
    CHECK(contains(r.out, "sequence of 3 frames at 15 fps (frame_0000 to frame_0002"));
    for (const char* f : {"sequence.json", "frame_0000/meta.json", "frame_0001/raw.npy",
                          "frame_0002/truth_velocity.npy", "frame_0002/truth_rig.json"})
        CHECK_MESSAGE(fs::exists(seq / f), f);
    const auto info = dtof::io::read_sequence_info(seq);
    REQUIRE(info.size() == 3);
    CHECK(info.frames[2].start_s == doctest::Approx(2.0 / 15.0));
    // every frame folder is a capture the plain tool reads
    r = run_tool("info " + quoted(seq / "frame_0001"));
    CHECK(r.status == 0);
    const auto m0 = nlohmann::json::parse(slurp(seq / "frame_0000" / "meta.json"));
    const auto m1 = nlohmann::json::parse(slurp(seq / "frame_0001" / "meta.json"));
    CHECK(m0["simulation"]["seed"] == 1);
    CHECK(m1["simulation"]["seed"] != 1);
    CHECK(m1["sequence_frame"]["index"] == 1);

    const fs::path out = work_dir() / "sideways_result";
    r = run_tool("reconstruct " + quoted(seq) + " --out " + quoted(out));
    REQUIRE(r.status == 0);
    CHECK(contains(r.out, "sequence: 3 frames at 15 fps, 160 x 120"));
    CHECK(contains(r.out, "frame_0002  t = 0.133333  s"));
    CHECK(contains(r.out, "velocity median |e|"));
    CHECK(contains(r.out, "3 result folders and velocity.png (animated PNG"));
    for (const char* f : {"frame_0000", "frame_0001", "frame_0002"}) {
        CAPTURE(f);
        const auto res = dtof::io::read_result(out / f); // the ordinary result folder
        CHECK(res.info["sequence_frame"]["start_s"].is_number());
        CHECK(res.info.contains("errors"));
    }
    const auto doc = nlohmann::json::parse(slurp(out / "sequence_result.json"));
    CHECK(doc["frame_count"] == 3);
    CHECK(doc["frames_per_second"] == 15.0);
    CHECK(doc["animation"]["range_from"] == "every frame's data");
    const auto png = summarise(slurp(out / "velocity.png"));
    CHECK(png.frames == 3);
    CHECK(png.types.rfind("IHDR acTL fcTL IDAT", 0) == 0);
    CHECK(png.delay_num == 1);
    CHECK(png.delay_den == 15);

    // the user's range, and a second run replacing the first
    r = run_tool("reconstruct " + quoted(seq) + " --quiet --velocity-range=-2,2 --out " +
                 quoted(out));
    REQUIRE(r.status == 0);
    const auto doc2 = nlohmann::json::parse(slurp(out / "sequence_result.json"));
    CHECK(doc2["animation"]["velocity_range_mps"][0] == -2.0);
    CHECK(doc2["animation"]["velocity_range_mps"][1] == 2.0);
    CHECK(doc2["animation"]["range_from"] == "the user");
    r = run_tool("reconstruct " + quoted(seq) + " --velocity-range 2,1 --out " +
                 quoted(work_dir() / "never"));
    CHECK(r.status == 2);
    CHECK(contains(r.err, "--velocity-range: LO must be below HI, got '2,1'"));
    CHECK_FALSE(fs::exists(work_dir() / "never"));
}

TEST_CASE("a broken sequence folder: one line naming the problem, no output") {
    const fs::path seq = work_dir() / "broken_seq";
    REQUIRE(
        run_tool("simulate --scene wall --preset mini --noise off --frames 2 --out " + quoted(seq))
            .status == 0);
    fs::remove_all(seq / "frame_0001");
    const fs::path out = work_dir() / "broken_result";
    const auto r = run_tool("reconstruct " + quoted(seq) + " --out " + quoted(out));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(contains(r.err, "frames[1].folder"));
    CHECK(contains(r.err, "which does not exist"));
    CHECK_FALSE(fs::exists(out));
}

TEST_CASE("clashing and bad sequence options are usage errors") {
    auto r = run_tool("simulate --scene wall --preset mini --frames 2 --sweep phases=2 --out " +
                      quoted(work_dir() / "clash"));
    CHECK(r.status == 2);
    CHECK(contains(r.err, "--frames and --sweep"));
    r = run_tool("simulate --scene wall --preset mini --frames 2 --fps 0 --out " +
                 quoted(work_dir() / "clash"));
    CHECK(r.status == 2);
    CHECK(contains(r.err, "--fps must be a positive number"));
    CHECK_FALSE(fs::exists(work_dir() / "clash"));
}

TEST_CASE("capture --frames 2: a sequence timed by the host clock, from the emulated rig") {
    const fs::path seq = work_dir() / "captured_seq";
    auto r = run_tool("capture --generator emulated --camera sim --preset mini --scene wall "
                      "--noise off --frames 2 --out " +
                      quoted(seq));
    REQUIRE(r.status == 0);
    CHECK(contains(r.out, "sequence of 2 frames (frame_0000 to frame_0001)"));
    const auto info = dtof::io::read_sequence_info(seq);
    REQUIRE(info.size() == 2);
    CHECK(info.frames[0].start_s == 0.0);
    CHECK(info.frames[1].start_s > 0.0);
    CHECK(info.frames_per_second == doctest::Approx(1.0 / info.frames[1].start_s));
    CHECK(contains(info.clock, "host clock"));
    CHECK(dtof::io::validate_capture(seq / "frame_0001").empty());
    const auto m1 = nlohmann::json::parse(slurp(seq / "frame_0001" / "meta.json"));
    CHECK(m1.contains("acquisition"));
    CHECK(m1["sequence_frame"]["index"] == 1);
    r = run_tool("reconstruct " + quoted(seq) + " --quiet --out " +
                 quoted(work_dir() / "captured_result"));
    CHECK(r.status == 0);
    CHECK(fs::exists(work_dir() / "captured_result" / "frame_0001" / "velocity.npy"));
}
