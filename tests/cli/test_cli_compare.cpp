// dtof compare-layouts as a user runs it: the layouts validated against the
// registry, bad numbers refused (exit status 2, one line, nothing written),
// the aligned table, comparison.json, comparison.csv and sheet.png, and a
// folder that is written whole or not at all.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tool_runner.hpp"

namespace fs = std::filesystem;
using namespace cli_test;

namespace {

const std::string bright = " --scene slanted_edge --preset mini --plan quadrature --photons 3e7 "
                           "--full-well 2e7 --no-falloff --max-speed 60 --seed 3 --threads 2";

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::string cur;
    for (char c : s) {
        if (c == sep) {
            out.push_back(cur);
            cur.clear();
        } else {
            cur += c;
        }
    }
    out.push_back(cur);
    return out;
}

} // namespace

TEST_CASE("compare-layouts: unknown layouts and bad numbers are usage errors, nothing written") {
    const fs::path out = work_dir() / "refused";
    struct bad {
        std::string args, says;
    };
    for (const bad& b :
         {bad{"--layouts sequential,zigzag", "unknown layout \"zigzag\"; known:"},
          bad{"--layouts sequential,,checkerboard", "empty layout name"},
          bad{"--layouts sequential,sequential", "named twice"},
          bad{"--photons -5", "--photons must be a positive"},
          bad{"--spacing 0", "--spacing must be a positive"},
          bad{"--frequency 1Hz", "frequency plan"}, bad{"--supersampling 0", "--supersampling"},
          bad{"--full-well -1", "--full-well"}}) {
        INFO(b.args);
        const auto r =
            run_tool("compare-layouts --preset mini " + b.args + " --out " + quoted(out.string()));
        CHECK(r.status == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.find(b.says) != std::string::npos);
        CHECK(r.err.rfind("dtof compare-layouts: ", 0) == 0);
        CHECK_FALSE(fs::exists(out));
    }
    // the unknown-layout message lists every registered layout
    const auto r = run_tool("compare-layouts --layouts zigzag --out " + quoted(out.string()));
    for (const char* known : {"sequential", "checkerboard", "dual_sensor"})
        CHECK(r.err.find(known) != std::string::npos);
}

TEST_CASE("compare-layouts: the table, comparison.json, comparison.csv and sheet.png") {
    const fs::path out = work_dir() / "cmp";
    const auto r = run_tool("compare-layouts" + bright + " --out " + quoted(out.string()));
    INFO(r.out << r.err);
    REQUIRE(r.status == 0);
    for (const char* f : {"comparison.json", "comparison.csv", "sheet.png"})
        CHECK(fs::exists(out / f));

    // the table: header with the layouts, every row right-aligned to the same width
    const auto text = split(r.out, '\n');
    std::size_t head = 0;
    while (head < text.size() && text[head].find("sequential") == std::string::npos)
        ++head;
    REQUIRE(head + 1 < text.size());
    CHECK(text[head].find("checkerboard") != std::string::npos);
    CHECK(text[head].find("dual_sensor") != std::string::npos);
    std::size_t rows = 0;
    for (std::size_t i = head; i < text.size() && text[i].rfind("(sigma", 0) != 0; ++i, ++rows)
        CHECK(text[i].size() == text[head].size());
    CHECK(rows > 20u);
    CHECK(r.out.find("10.5 ms") != std::string::npos); // sequential: 4 slots, 3 ms apart, T 1.5 ms
    CHECK(r.out.find("4 at 0, 3, 6, 9 ms") != std::string::npos);
    CHECK(r.out.find("2 at 0, 3 ms") != std::string::npos);
    CHECK(r.out.find(" m/s") != std::string::npos);

    // comparison.json: the layouts in order, the hand-computed schedule and plan ranges
    const auto j = nlohmann::json::parse(slurp(out / "comparison.json"));
    CHECK(j["format"] == "dtof-layout-comparison");
    REQUIRE(j["layouts"].size() == 3u);
    const double capture[] = {10.5e-3, 4.5e-3, 4.5e-3};
    const char* names[] = {"sequential", "checkerboard", "dual_sensor"};
    for (int i = 0; i < 3; ++i) {
        const auto& l = j["layouts"][i];
        CHECK(l["layout"] == names[i]);
        CHECK(l["capture_time_s"].get<double>() == doctest::Approx(capture[i]));
        CHECK(l["ambiguity"]["depth_range_m"].get<double>() ==
              doctest::Approx(299792458.0 / (2 * 30e6)).epsilon(1e-3));
        CHECK(l["ambiguity"]["velocity_range_mps"].get<double>() ==
              doctest::Approx(299792458.0 / (4 * 30e6 * 3e-3)).epsilon(1e-3));
        std::size_t sum = 0;
        for (const auto& [k, v] : l["reasons"].items())
            sum += v.get<std::size_t>();
        CHECK(sum == 24u * 18u);
    }
    CHECK(j["settings"]["photons_per_exposure_at_1m"].get<double>() == doctest::Approx(3e7));
    // the sheet's colour scale per row, shared by the layouts
    REQUIRE(j["sheet"]["rows"].size() == 4u);
    for (const auto& row : j["sheet"]["rows"])
        CHECK(row["lo"].get<double>() < row["hi"].get<double>());
    CHECK(j["sheet"]["columns"].size() == 3u);

    // comparison.csv: one line per layout, the same columns, the same numbers as the JSON
    const auto csv = split(slurp(out / "comparison.csv"), '\n');
    REQUIRE(csv.size() >= 4u);
    const auto header = split(csv[0], ',');
    CHECK(header[0] == "layout");
    std::size_t at = 0;
    while (at < header.size() && header[at] != "capture_time_s")
        ++at;
    REQUIRE(at < header.size());
    for (int i = 0; i < 3; ++i) {
        const auto cells = split(csv[static_cast<std::size_t>(i) + 1], ',');
        CHECK(cells.size() == header.size());
        CHECK(cells[0] == names[i]);
        CHECK(std::stod(cells[at]) == doctest::Approx(capture[i]));
    }

    // sheet.png: a PNG
    const std::string png = slurp(out / "sheet.png");
    REQUIRE(png.size() > 24u);
    CHECK(png.compare(1, 3, "PNG") == 0);
}

TEST_CASE("compare-layouts: written whole or not at all, never over another folder") {
    const fs::path out = work_dir() / "whole";
    REQUIRE(
        run_tool("compare-layouts" + bright + " --layouts sequential --out " + quoted(out.string()))
            .status == 0);
    const std::string before = slurp(out / "comparison.json");
    // a refused run leaves the earlier comparison as it was
    CHECK(run_tool("compare-layouts --layouts sequential,nope --out " + quoted(out.string()))
              .status == 2);
    CHECK(slurp(out / "comparison.json") == before);
    // a second comparison replaces it completely
    REQUIRE(run_tool("compare-layouts" + bright + " --layouts checkerboard --out " +
                     quoted(out.string()))
                .status == 0);
    const auto j = nlohmann::json::parse(slurp(out / "comparison.json"));
    REQUIRE(j["layouts"].size() == 1u);
    CHECK(j["layouts"][0]["layout"] == "checkerboard");
    // a folder that is not a comparison is never replaced, and is named
    const fs::path other = work_dir() / "other";
    fs::create_directories(other);
    std::ofstream(other / "keep.txt") << "mine\n";
    const auto r = run_tool("compare-layouts" + bright + " --layouts sequential --out " +
                            quoted(other.string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("other") != std::string::npos);
    CHECK(fs::exists(other / "keep.txt"));
    CHECK_FALSE(fs::exists(other / "comparison.json"));
}
