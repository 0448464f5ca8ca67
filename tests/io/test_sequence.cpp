// Sequence folders: a round trip (sequence.json and every frame's capture),
// every frame folder a valid capture on its own, and bad folders refused
// with an error naming the problem: a missing frame folder, a frame count
// that disagrees, start times that do not increase, frames whose size or
// plan differ. Writing leaves no partial sequence and an existing good one
// untouched.
#include <doctest/doctest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <dtof/io/capture.hpp>
#include <dtof/io/sequence.hpp>

#include "temp_dir.hpp"

namespace io = dtof::io;
namespace fs = std::filesystem;
using dtof_test::entries;
using dtof_test::error_of;
using dtof_test::slurp;
using dtof_test::spit;
using dtof_test::temp_dir;

namespace {

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

/// Frame n of a small capture taken n * 0.1 s later: every time shifted.
dtof::capture frame_capture(int n) {
    dtof::capture c;
    c.meta.width = 3;
    c.meta.height = 2;
    c.meta.exposure_s = 1e-3;
    c.meta.illumination_hz = 20e6;
    const double t = 0.1 * n;
    c.meta.subframes = {{20001000.0, 0.0, t, 0}, {20e6, 0.0, t + 0.002, 1}};
    c.meta.reference_time_s = t;
    c.raw.planes = 2;
    c.raw.height = 2;
    c.raw.width = 3;
    for (int i = 0; i < 12; ++i)
        c.raw.pixels.push_back(static_cast<float>(100 * n + i));
    return c;
}

std::vector<dtof::capture> frames(int count) {
    std::vector<dtof::capture> v;
    for (int n = 0; n < count; ++n)
        v.push_back(frame_capture(n));
    return v;
}

nlohmann::json document(const fs::path& dir) {
    return nlohmann::json::parse(slurp(dir / io::sequence_file));
}

void rewrite(const fs::path& dir, const nlohmann::json& doc) {
    spit(dir / io::sequence_file, doc.dump(2));
}

} // namespace

TEST_CASE("a sequence folder round trips: sequence.json, and every frame a capture of its own") {
    temp_dir tmp;
    const auto dir = tmp / "seq";
    const auto s = io::steady_sequence(3, 10.0);
    io::write_sequence(dir, s, frames(3));

    CHECK(entries(tmp.path()) == std::vector<std::string>{"seq"}); // no staging folder left
    CHECK(entries(dir) ==
          std::vector<std::string>{"frame_0000", "frame_0001", "frame_0002", "sequence.json"});
    const auto doc = document(dir);
    CHECK(doc["format"] == "dtof-sequence");
    CHECK(doc["version"] == 1);
    CHECK(doc["frame_count"] == 3);
    CHECK(doc["frames_per_second"] == 10.0);
    CHECK(doc["frames"][2]["folder"] == "frame_0002");
    CHECK(doc["frames"][2]["start_s"].get<double>() == doctest::Approx(0.2).epsilon(1e-15));

    CHECK(io::is_sequence(dir));
    CHECK_FALSE(io::is_sequence(dir / "frame_0000"));
    CHECK(io::validate_sequence(dir).empty());
    const auto back = io::read_sequence_info(dir);
    REQUIRE(back.size() == 3);
    CHECK(back.frames_per_second == 10.0);
    for (std::size_t n = 0; n < 3; ++n) {
        CHECK(back.frames[n].folder == io::frame_folder_name(n, 3));
        CHECK(back.frames[n].start_s == s.frames[n].start_s);
        // each frame is an ordinary capture folder: the plain reader reads it
        CHECK(io::validate_capture(dir / back.frames[n].folder).empty());
        const auto c = io::read_sequence_frame(dir, back, n);
        const auto want = frame_capture(static_cast<int>(n));
        CHECK(c.raw.pixels == want.raw.pixels);
        CHECK(c.meta.subframes == want.meta.subframes);
        CHECK(c.meta.reference_time_s == want.meta.reference_time_s);
    }
}

TEST_CASE("frame folder names sort in frame order beyond 10000 frames") {
    CHECK(io::frame_folder_name(7, 3) == "frame_0007");
    CHECK(io::frame_folder_name(9999, 10000) == "frame_9999");
    CHECK(io::frame_folder_name(42, 10001) == "frame_00042");
    CHECK(io::frame_folder_name(10000, 10001) == "frame_10000");
}

TEST_CASE("a bad sequence folder is refused with an error naming the problem") {
    temp_dir tmp;
    const auto good = tmp / "good";
    io::write_sequence(good, io::steady_sequence(3, 10.0), frames(3));
    int copies = 0;
    auto copy = [&] {
        const auto d = tmp / ("bad" + std::to_string(copies++));
        fs::copy(good, d, fs::copy_options::recursive);
        return d;
    };

    SUBCASE("a missing frame folder") {
        const auto d = copy();
        fs::remove_all(d / "frame_0001");
        const auto e = error_of([&] { io::read_sequence_info(d); });
        CHECK(contains(e, "frames[1].folder"));
        CHECK(contains(e, "frame_0001, which does not exist"));
    }
    SUBCASE("a frame count that disagrees with the list") {
        const auto d = copy();
        auto doc = document(d);
        doc["frame_count"] = 4;
        rewrite(d, doc);
        const auto e = error_of([&] { io::read_sequence_info(d); });
        CHECK(contains(e, "\"frame_count\" is 4 but \"frames\" lists 3 frames"));
    }
    SUBCASE("start times that do not increase") {
        const auto d = copy();
        auto doc = document(d);
        doc["frames"][2]["start_s"] = 0.1;
        rewrite(d, doc);
        const auto e = error_of([&] { io::read_sequence_info(d); });
        CHECK(contains(e, "\"frames[2].start_s\""));
        CHECK(contains(e, "the start times must increase"));
    }
    SUBCASE("a frame of another size") {
        const auto d = copy();
        auto c = frame_capture(1);
        c.meta.width = 2;
        c.raw.width = 2;
        c.raw.pixels.resize(8);
        io::write_capture(d / "frame_0001", c, nullptr, true);
        const auto e = error_of([&] { io::read_sequence_info(d); });
        CHECK(contains(e, "frame 1 is 2 x 2 pixels, the first frame 3 x 2"));
    }
    SUBCASE("a frame of another plan") {
        const auto d = copy();
        auto c = frame_capture(2);
        c.meta.subframes[0].sensor_frequency_hz = 20002000.0;
        io::write_capture(d / "frame_0002", c, nullptr, true);
        const auto e = error_of([&] { io::read_sequence_info(d); });
        CHECK(contains(e, "frame 2 subframe 0 has f = 20002000"));
    }
    SUBCASE("subframes timed differently within a frame") {
        const auto d = copy();
        auto c = frame_capture(2);
        c.meta.subframes[1].start_s += 0.001;
        io::write_capture(d / "frame_0002", c, nullptr, true);
        const auto e = error_of([&] { io::read_sequence_info(d); });
        CHECK(contains(e, "subframe 1 starts 0.003"));
    }
    SUBCASE("a frame that is not a valid capture") {
        const auto d = copy();
        fs::remove(d / "frame_0000" / "raw.npy");
        const auto e = error_of([&] { io::read_sequence_info(d); });
        CHECK(contains(e, "frame 0 is not a valid capture"));
        CHECK(contains(e, "raw.npy"));
    }
    SUBCASE("a document of another format, or without its keys") {
        const auto d = copy();
        auto doc = document(d);
        doc["format"] = "dtof-sweep";
        doc.erase("frames_per_second");
        rewrite(d, doc);
        const auto all = io::validate_sequence(d);
        REQUIRE(all.size() == 2);
        CHECK(contains(all[0], "\"format\" must be \"dtof-sequence\""));
        CHECK(contains(all[1], "\"frames_per_second\" must be a positive number"));
    }
    SUBCASE("no sequence.json") {
        const auto e = error_of([&] { io::read_sequence_info(tmp / "good" / "frame_0000"); });
        CHECK(contains(e, "every sequence folder needs sequence.json"));
    }
    SUBCASE("two frames in one folder") {
        const auto d = copy();
        auto doc = document(d);
        doc["frames"][1]["folder"] = "frame_0000";
        rewrite(d, doc);
        CHECK(contains(error_of([&] { io::read_sequence_info(d); }),
                       "is already an earlier frame's folder"));
    }
}

TEST_CASE("writing a sequence leaves no partial folder and an existing good one untouched") {
    temp_dir tmp;
    const auto dir = tmp / "seq";
    io::write_sequence(dir, io::steady_sequence(2, 5.0), frames(2));
    const std::string before = slurp(dir / io::sequence_file);
    const std::string raw_before = slurp(dir / "frame_0001" / "raw.npy");

    SUBCASE("a frame that fails to write") {
        const auto e = error_of([&] {
            io::write_sequence(
                dir, io::steady_sequence(3, 5.0),
                [&](std::size_t n, const fs::path& folder) {
                    if (n == 2) throw dtof::io_error("the camera went away");
                    io::write_capture(folder, frame_capture(static_cast<int>(n)));
                },
                true);
        });
        CHECK(contains(e, "the camera went away"));
    }
    SUBCASE("frames that do not make one sequence") {
        auto v = frames(3);
        v[2].meta.exposure_s = 2e-3;
        const auto e =
            error_of([&] { io::write_sequence(dir, io::steady_sequence(3, 5.0), v, true); });
        CHECK(contains(e, "the frames as written do not make a sequence"));
        CHECK(contains(e, (dir / "frame_0002").string() + ": frame 2 has"));
        CHECK_FALSE(contains(e, ".tmp-"));
        CHECK(contains(e, "frame 2 has f_g = 20000000"));
        CHECK(contains(e, "T = 0.002 s; the first frame"));
    }
    SUBCASE("times that do not increase") {
        auto s = io::steady_sequence(3, 5.0);
        s.frames[2].start_s = s.frames[1].start_s;
        const auto e = error_of([&] { io::write_sequence(dir, s, frames(3), true); });
        CHECK(contains(e, "the start times must increase"));
    }
    SUBCASE("an existing folder without overwrite") {
        const auto e =
            error_of([&] { io::write_sequence(dir, io::steady_sequence(3, 5.0), frames(3)); });
        CHECK(contains(e, "already exists"));
    }
    CHECK(entries(tmp.path()) == std::vector<std::string>{"seq"});
    CHECK(slurp(dir / io::sequence_file) == before);
    CHECK(slurp(dir / "frame_0001" / "raw.npy") == raw_before);
    CHECK(entries(dir) == std::vector<std::string>{"frame_0000", "frame_0001", "sequence.json"});

    SUBCASE("a capture folder is not replaced by a sequence") {
        io::write_capture(tmp / "cap", frame_capture(0));
        CHECK(contains(error_of([&] {
                           io::write_sequence(tmp / "cap", io::steady_sequence(2, 5.0), frames(2),
                                              true);
                       }),
                       "not a sequence folder (it has no sequence.json)"));
    }
}
