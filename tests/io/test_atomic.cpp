// Atomic folder writes: a folder appears complete or not at all, a failed
// write leaves no output and an existing folder untouched, and only folders
// of the right kind are replaced. Result folders round trip.
#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <dtof/io/capture.hpp>
#include <dtof/io/result.hpp>

#include "temp_dir.hpp"

namespace io = dtof::io;
namespace fs = std::filesystem;
using dtof_test::entries;
using dtof_test::error_of;
using dtof_test::slurp;
using dtof_test::spit;
using dtof_test::temp_dir;

namespace {

dtof::capture small_capture(float value) {
    dtof::capture c;
    c.meta.width = 3;
    c.meta.height = 2;
    c.meta.exposure_s = 1e-3;
    c.meta.illumination_hz = 20e6;
    c.meta.subframes = {{20001000.0, 0.0, 0.0, 0}, {20e6, 0.0, 0.002, 1}};
    c.raw.planes = 2;
    c.raw.height = 2;
    c.raw.width = 3;
    c.raw.pixels.assign(12, value);
    return c;
}

io::result_maps small_result(float v) {
    io::result_maps r;
    r.velocity_mps = dtof::image_buffer<float>(5, 4);
    r.depth_m = dtof::image_buffer<float>(5, 4);
    r.amplitude = dtof::image_buffer<float>(5, 4, 100.0f * v);
    for (int i = 0; i < 20; ++i) {
        r.velocity_mps[std::size_t(i)] = v * static_cast<float>(i - 10);
        r.depth_m[std::size_t(i)] = 1.0f + 0.1f * static_cast<float>(i);
    }
    r.velocity_mps[7] = std::numeric_limits<float>::quiet_NaN();
    return r;
}

} // namespace

TEST_CASE("atomic: a failing fill leaves no output, and an existing folder untouched") {
    temp_dir tmp;
    const auto target = tmp / "out";
    auto failing = [](const fs::path& staging) {
        io::write_file(staging / "a.txt", {"partial"}, true);
        throw std::runtime_error("disk full (simulated)");
    };
    // No target yet: nothing appears, no staging folder is left.
    CHECK(error_of([&] {
              io::write_folder_atomically(target, failing, {true, "", "test"});
          }) == "disk full (simulated)");
    CHECK(entries(tmp.path()).empty());

    // An existing folder survives a failed replacement byte for byte.
    io::write_folder_atomically(
        target, [](const fs::path& s) { io::write_file(s / "a.txt", {"old"}, true); });
    CHECK(entries(tmp.path()) == std::vector<std::string>{"out"});
    CHECK_THROWS(io::write_folder_atomically(target, failing, {true, "", "test"}));
    CHECK(entries(tmp.path()) == std::vector<std::string>{"out"});
    CHECK(entries(target) == std::vector<std::string>{"a.txt"});
    CHECK(slurp(target / "a.txt") == "old");

    // A successful replacement swaps the whole folder; nothing else remains.
    io::write_folder_atomically(target,
                                [](const fs::path& s) {
                                    io::write_file(s / "b.txt", {"new"}, true);
                                    io::write_file(s / "c.txt", {"more"}, true);
                                },
                                {true, "", "test"});
    CHECK(entries(tmp.path()) == std::vector<std::string>{"out"});
    CHECK(entries(target) == std::vector<std::string>{"b.txt", "c.txt"});
    CHECK(slurp(target / "b.txt") == "new");
}

TEST_CASE("atomic: nested files written without flushing arrive whole, the old folder goes") {
    temp_dir tmp;
    const fs::path target = tmp / "nested";
    auto fill = [](const std::string& text) {
        return [text](const fs::path& s) {
            fs::create_directories(s / "a" / "b");
            for (int i = 0; i < 20; ++i)
                io::write_file(s / ("f" + std::to_string(i) + ".txt"), {text});
            io::write_file(s / "a" / "b" / "deep.txt", {text, "!"});
            io::detail::write_file_flushed(s / "a" / "started.txt", {text},
                                           io::detail::flush::start);
        };
    };
    io::write_folder_atomically(target, fill("one"));
    CHECK(slurp(target / "f19.txt") == "one");
    CHECK(slurp(target / "a" / "b" / "deep.txt") == "one!");
    io::write_folder_atomically(target, fill("two"), {true, "", "test"});
    CHECK(slurp(target / "f0.txt") == "two");
    CHECK(slurp(target / "a" / "started.txt") == "two");
    // Nothing is left beside the target: no staging folder, no old folder.
    CHECK(entries(tmp.path()) == std::vector<std::string>{"nested"});
    // A folder that cannot be listed or flushed is an error naming it.
    CHECK_THROWS_AS(io::detail::sync_tree(tmp / "missing"), dtof::io_error);
}

TEST_CASE("atomic: a fill that flushed its own files replaces the old folder") {
    temp_dir tmp;
    const auto dir = tmp / "out";
    for (const char* text : {"first", "second"}) {
        io::write_folder_atomically(
            dir,
            [&](const fs::path& staging) {
                io::write_file(staging / "a.txt", {text, "!"}, true);
                io::write_file(staging / "b.txt", {"", text, "", "?"}, true);
            },
            {true, "a.txt", "output"}, io::staged_files::flushed);
        CHECK(io::read_file(dir / "a.txt") == std::string(text) + "!");
        CHECK(io::read_file(dir / "b.txt") == std::string(text) + "?");
        CHECK(entries(tmp.path()) == std::vector<std::string>{"out"});
    }
}

TEST_CASE("atomic: concurrent work visits every index once") {
    for (std::size_t n : {0u, 1u, 3u, 50u})
        for (std::size_t threads : {1u, 2u, 8u}) {
            std::vector<std::atomic<int>> seen(n);
            io::detail::run_concurrently(n, threads, [&](std::size_t i) { ++seen[i]; });
            for (std::size_t i = 0; i < n; ++i)
                CHECK(seen[i] == 1);
        }
}

TEST_CASE("atomic: what may be replaced") {
    temp_dir tmp;
    auto writes_x = [](const fs::path& s) { io::write_file(s / "x", {"x"}, true); };
    // Without permission an existing folder stays.
    fs::create_directories(tmp / "exists");
    spit(tmp / "exists" / "keep.txt", "keep");
    CHECK(error_of([&] {
              io::write_folder_atomically(tmp / "exists", writes_x);
          }).find("already exists") != std::string::npos);
    // With permission, only a folder of the right kind (or an empty one).
    CHECK(error_of([&] {
              io::write_folder_atomically(tmp / "exists", writes_x, {true, "meta.json", "capture"});
          }).find("refusing to replace it: not a capture folder (it has no meta.json)") !=
          std::string::npos);
    CHECK(slurp(tmp / "exists" / "keep.txt") == "keep");
    fs::create_directories(tmp / "empty");
    io::write_folder_atomically(tmp / "empty", writes_x, {true, "meta.json", "capture"});
    CHECK(entries(tmp / "empty") == std::vector<std::string>{"x"});
    // A file is never replaced by a folder.
    spit(tmp / "file", "data");
    CHECK(error_of([&] {
              io::write_folder_atomically(tmp / "file", writes_x, {true, "", "test"});
          }).find("exists and is not a folder") != std::string::npos);
    CHECK(slurp(tmp / "file") == "data");
    // Missing parents are created; a trailing separator names the same folder.
    io::write_folder_atomically((tmp / "a" / "b" / "c").string() + "/", writes_x);
    CHECK(fs::exists(tmp / "a" / "b" / "c" / "x"));
    CHECK(entries(tmp / "a" / "b") == std::vector<std::string>{"c"});
    CHECK(error_of([&] {
              io::write_folder_atomically(tmp / "..", writes_x);
          }).find("not a usable folder name") != std::string::npos);
    CHECK(entries(tmp.path()) == std::vector<std::string>{"a", "empty", "exists", "file"});
}

TEST_CASE("atomic: capture folders are replaced only when asked, and never by a bad capture") {
    temp_dir tmp;
    const auto dir = tmp / "cap";
    io::write_capture(dir, small_capture(1.0f));
    const std::string meta_before = slurp(dir / "meta.json");
    const std::string raw_before = slurp(dir / "raw.npy");

    CHECK(error_of([&] { io::write_capture(dir, small_capture(2.0f)); }).find("already exists") !=
          std::string::npos);
    auto bad = small_capture(3.0f);
    bad.meta.exposure_s = -1.0;
    CHECK(error_of([&] { io::write_capture(dir, bad, nullptr, true); }).find("exposure_s") !=
          std::string::npos);
    auto bad_truth_size = small_capture(3.0f);
    io::capture_truth t;
    t.velocity_mps = dtof::image_buffer<float>(3, 2);
    t.velocity_mps.pixels.resize(5);
    CHECK_THROWS_AS(io::write_capture(dir, bad_truth_size, &t, true), dtof::io_error);
    CHECK(slurp(dir / "meta.json") == meta_before);
    CHECK(slurp(dir / "raw.npy") == raw_before);
    CHECK(entries(tmp.path()) == std::vector<std::string>{"cap"});

    io::write_capture(dir, small_capture(2.0f), nullptr, true);
    CHECK(io::read_capture(dir).raw.pixels == std::vector<float>(12, 2.0f));
    CHECK(entries(tmp.path()) == std::vector<std::string>{"cap"});
    // A result folder is not a capture folder.
    io::write_result(tmp / "res", small_result(1.0f), {{"estimator", "ratio"}});
    CHECK(error_of([&] {
              io::write_capture(tmp / "res", small_capture(1.0f), nullptr, true);
          }).find("not a capture folder") != std::string::npos);
}

TEST_CASE("result: write, read back, replace") {
    temp_dir tmp;
    const auto dir = tmp / "res";
    const nlohmann::json info = {{"estimator", "ratio"},
                                 {"plan", {{"k", 45000}, {"l", 45001}}},
                                 {"rmse_velocity_mps", std::nan("")}};
    io::write_result(dir, small_result(1.0f), info);
    CHECK(entries(dir) == std::vector<std::string>{"amplitude.npy", "amplitude.png", "depth.npy",
                                                   "depth.png", "result.json", "sheet.png",
                                                   "velocity.npy", "velocity.png"});
    auto r = io::read_result(dir);
    CHECK(r.maps.width() == 5);
    CHECK(r.maps.height() == 4);
    CHECK(r.maps.velocity_mps[0] == -10.0f);
    CHECK(std::isnan(r.maps.velocity_mps[7]));
    CHECK(r.maps.depth_m[19] == 1.0f + 0.1f * 19.0f);
    CHECK(r.maps.amplitude.pixels == std::vector<float>(20, 100.0f));
    CHECK(r.info["estimator"] == "ratio");
    CHECK(r.info["plan"]["l"] == 45001);
    CHECK(r.info["rmse_velocity_mps"].is_null()); // strict JSON: NaN becomes null
    CHECK(io::read_npy_header(dir / "depth.npy").shape == std::vector<std::size_t>{4, 5});

    // Replaced by a newer result; nothing is left beside it.
    io::write_result(dir, small_result(2.0f), {{"estimator", "quadrature"}});
    r = io::read_result(dir);
    CHECK(r.maps.velocity_mps[0] == -20.0f);
    CHECK(r.info["estimator"] == "quadrature");
    CHECK(entries(tmp.path()) == std::vector<std::string>{"res"});

    // A bad result fails before anything is written and keeps the old one.
    auto bad = small_result(3.0f);
    bad.depth_m.pixels.pop_back();
    CHECK(error_of([&] {
              io::write_result(dir, bad, {});
          }).find("depth has 19 values, expected height x width") != std::string::npos);
    CHECK(error_of([&] {
              io::write_result(dir, small_result(3.0f), nlohmann::json::array());
          }).find("result.json must be a JSON object") != std::string::npos);
    io::result_images bad_range;
    bad_range.depth_range = io::display_range{2.0, 1.0};
    CHECK(error_of([&] {
              io::write_result(dir, small_result(3.0f), {}, bad_range);
          }).find("depth.png") != std::string::npos);
    CHECK(error_of([&] {
              io::write_result(dir, small_result(3.0f), {}, {}, false);
          }).find("already exists") != std::string::npos);
    CHECK(io::read_result(dir).maps.velocity_mps[0] == -20.0f);
    CHECK(entries(tmp.path()) == std::vector<std::string>{"res"});

    // A capture folder is never replaced by a result.
    io::write_capture(tmp / "cap", small_capture(1.0f));
    CHECK(error_of([&] {
              io::write_result(tmp / "cap", small_result(1.0f), {});
          }).find("refusing to replace it: not a result folder (it has no result.json)") !=
          std::string::npos);
    CHECK(fs::exists(tmp / "cap" / "raw.npy"));

    // Reading checks the pieces.
    fs::remove(dir / "depth.png");
    CHECK(error_of([&] { io::read_result(dir); }).find("depth.png: file not found") !=
          std::string::npos);
}
