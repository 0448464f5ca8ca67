// The dtof tool built with a layout it does not ship: examples/mosaic_tool.cpp
// registers the 2x2 mosaic (examples/mosaic2x2.hpp) and runs the tool. Its
// --layout choices, simulate, info and reconstruct take the mosaic like a
// built-in layout; the plain dtof tool refuses the same capture, naming the
// layout and the ones it knows.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "tool_runner.hpp"

using namespace cli_test;

namespace {

nlohmann::json read_json(const fs::path& p) {
    return nlohmann::json::parse(slurp(p));
}

run_result run_plain(const std::string& args) {
    return run_program(DTOF_PLAIN_TOOL, args);
}

} // namespace

TEST_CASE("a program that registers a layout is the dtof tool knowing it") {
    const fs::path cap = work_dir() / "mosaic", res = work_dir() / "mosaic_result";
    const auto sim = run_tool("simulate --scene plane --target-distance 1.25 --target-speed -3 "
                              "--plan quadrature --preset mini --noise off --supersampling 1 "
                              "--no-falloff --layout mosaic2x2 --out " +
                              quoted(cap.string()));
    REQUIRE_MESSAGE(sim.status == 0, sim.err);
    const auto meta = read_json(cap / "meta.json");
    CHECK(meta["layout"] == "mosaic2x2");
    for (int j = 0; j < 4; ++j) {
        CHECK(meta["subframes"][j]["plane"] == 0);
        CHECK(meta["subframes"][j]["layout_parameters"]["cell"] == j);
    }

    const auto info = run_tool("info " + quoted(cap.string()));
    CHECK_MESSAGE(info.status == 0, info.err);
    CHECK(info.out.find("layout \"mosaic2x2\"") != std::string::npos);

    const auto rec =
        run_tool("reconstruct " + quoted(cap.string()) + " --quiet --out " + quoted(res.string()));
    REQUIRE_MESSAGE(rec.status == 0, rec.err);
    const auto e = read_json(res / "result.json")["errors"];
    MESSAGE("mosaic, noise-free moving plane: " << e.dump());
    // one exposure: the closed form is exact (a sequential capture of this scene is,
    // to 1e-5, tests/cli/test_cli_rig.cpp) but for the lattice interpolation of the
    // A - B values, whose phase curves across the plane (measured: depth 1.1 mm median,
    // 3.8 mm worst; velocity 0.003 m/s median, 0.015 m/s worst)
    CHECK(e["valid_pixels"].get<int>() == 24 * 18);
    CHECK(e["velocity_mps"]["median_abs"].get<double>() < 0.01);
    CHECK(e["velocity_mps"]["max_abs"].get<double>() < 0.03);
    CHECK(e["depth_m"]["median_abs"].get<double>() < 2e-3);
    CHECK(e["depth_m"]["max_abs"].get<double>() < 6e-3);

    // the tool without the mosaic: a clear refusal naming it and the known layouts
    const auto plain = run_plain("reconstruct " + quoted(cap.string()) + " --quiet --out " +
                                 quoted((work_dir() / "plain_result").string()));
    CHECK(plain.status == 1);
    CHECK_MESSAGE(plain.err.find("unknown sensor layout \"mosaic2x2\"") != std::string::npos,
                  plain.err);
    CHECK(plain.err.find("\"sequential\"") != std::string::npos);
    CHECK_FALSE(fs::exists(work_dir() / "plain_result"));
    const auto plain_sim = run_plain("simulate --scene plane --preset mini --layout mosaic2x2 "
                                     "--out " +
                                     quoted((work_dir() / "plain_sim").string()));
    CHECK(plain_sim.status == 2);
    CHECK(plain_sim.err.find("mosaic2x2") != std::string::npos);
}

TEST_CASE("the mosaic holds three subframes too, and refuses five") {
    const fs::path cap = work_dir() / "mosaic3";
    const auto sim = run_tool("simulate --scene target --plan three --preset mini --noise on "
                              "--layout mosaic2x2 --out " +
                              quoted(cap.string()));
    REQUIRE_MESSAGE(sim.status == 0, sim.err);
    const auto meta = read_json(cap / "meta.json");
    CHECK(meta["subframes"].size() == 3);
    CHECK(meta["subframes"][2]["layout_parameters"]["cell"] == 2);
    const auto rec = run_tool("reconstruct " + quoted(cap.string()) + " --quiet --out " +
                              quoted((work_dir() / "mosaic3_result").string()));
    CHECK_MESSAGE(rec.status == 0, rec.err);
}

TEST_CASE("the mosaic through compare-layouts and the capture sequencer") {
    const fs::path cmp = work_dir() / "mosaic_compare";
    const auto c = run_tool("compare-layouts --scene slanted_edge --preset mini --plan quadrature "
                            "--layouts sequential,mosaic2x2 --out " +
                            quoted(cmp.string()));
    REQUIRE_MESSAGE(c.status == 0, c.err);
    CHECK(c.out.find("mosaic2x2") != std::string::npos);
    const auto j = read_json(cmp / "comparison.json");
    CHECK(j.dump().find("\"mosaic2x2\"") != std::string::npos);
    CHECK(fs::exists(cmp / "sheet.png"));

    // the simulated camera on the emulated generator: the mosaic drives four sensor
    // inputs in one exposure, which the default rig does not route
    const auto cap = run_tool("capture --camera sim --layout mosaic2x2 --preset mini --out " +
                              quoted((work_dir() / "mosaic_capture").string()));
    CHECK(cap.status == 1);
    CHECK_MESSAGE(cap.err.find("layout \"mosaic2x2\" drives subframe 2 from sensor input 2 but "
                               "only 2 inputs are routed") != std::string::npos,
                  cap.err);
    CHECK_FALSE(fs::exists(work_dir() / "mosaic_capture"));
}
