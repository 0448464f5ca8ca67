// The dtof tool, run as a program: exit status 2 for bad usage, 1 for bad
// data, each with one line on stderr; `design --json` against the plan's
// formulas worked out here; a result folder is written whole or not at all.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "dtof/io/capture.hpp"
#include "dtof/io/result.hpp"

#include "tool_runner.hpp"

namespace fs = std::filesystem;
using namespace cli_test;

namespace {

/// A small noise-free capture (simultaneous quadrature on two sensors).
fs::path small_capture() {
    static const fs::path dir = [] {
        const fs::path d = work_dir() / "target";
        const auto r = run_tool(
            "simulate --scene target --preset pmd19k --plan quadrature --layout dual_sensor "
            "--simultaneous --noise off --supersampling 1 --out " +
            quoted(d.string()));
        REQUIRE(r.status == 0);
        return d;
    }();
    return dir;
}

} // namespace

TEST_CASE("bad usage exits with 2 and one line on stderr") {
    const std::string cap = quoted(small_capture().string());
    for (const std::string& args : {
             std::string(""),
             std::string("frobnicate"),
             std::string("design --frequency 30MHz"),
             std::string("design --frequency fast --exposure 1.5ms"),
             std::string("design --frequency 30MHz --exposure -1ms"),
             std::string("design --frequency 30MHz --exposure 1.5ms --offset 0"),
             std::string("simulate --scene fan --preset pmd19k"),
             std::string("simulate --scene nowhere --preset pmd19k --out x"),
             std::string("simulate --scene fan --preset pmd19k --layout hexagonal --out x"),
             std::string("simulate --scene fan --preset pmd19k --supersampling 0 --out x"),
             "reconstruct " + cap + " --out y --estimator magic",
             "reconstruct " + cap + " --out y --min-snr -1",
             std::string("reconstruct --out y"),
             std::string("info"),
         }) {
        CAPTURE(args);
        const auto r = run_tool(args);
        CHECK(r.status == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.rfind("dtof", 0) == 0);
    }
}

TEST_CASE("bad data exits with 1 and one line on stderr naming the problem") {
    const fs::path w = work_dir();
    // a folder that is not there
    auto r = run_tool("reconstruct " + quoted((w / "missing").string()) + " --out " +
                      quoted((w / "r1").string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("meta.json") != std::string::npos);
    CHECK_FALSE(fs::exists(w / "r1"));

    // meta.json that is not JSON
    fs::create_directories(w / "broken");
    std::ofstream(w / "broken" / "meta.json") << "{ \"format\": \"dtof-capture\", ";
    r = run_tool("reconstruct " + quoted((w / "broken").string()) + " --out " +
                 quoted((w / "r2").string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    r = run_tool("info " + quoted((w / "broken").string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);

    // a valid capture without a heterodyne subframe cannot give velocity
    dtof::capture c;
    c.meta.width = 4;
    c.meta.height = 3;
    c.meta.exposure_s = 1.5e-3;
    c.meta.illumination_hz = 30e6;
    c.meta.layout = "sequential";
    for (int j = 0; j < 3; ++j)
        c.meta.subframes.push_back({30e6, j * 1.0, 0.0, j});
    c.raw = {3, 3, 4, std::vector<float>(36, 100.0f)};
    dtof::io::write_capture(w / "homodyne", c);
    r = run_tool("reconstruct " + quoted((w / "homodyne").string()) + " --out " +
                 quoted((w / "r3").string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("heterodyne") != std::string::npos);

    // the quadrature estimator on a 3-subframe capture
    const fs::path three = w / "three";
    REQUIRE(run_tool("simulate --scene wall --preset pmd19k --noise off --supersampling 1 --out " +
                     quoted(three.string()))
                .status == 0);
    r = run_tool("reconstruct " + quoted(three.string()) + " --out " + quoted((w / "r4").string()) +
                 " --estimator quadrature");
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("pi/2") != std::string::npos);
}

TEST_CASE("design --json parses and agrees with the plan worked out by hand") {
    const auto r = run_tool("design --frequency 30MHz --exposure 1.5ms --electrons 1e5 --json");
    REQUIRE(r.status == 0);
    const auto j = nlohmann::json::parse(r.out);
    for (const char* key : {"k", "l", "illumination_hz", "heterodyne_hz", "unambiguous_range_m",
                            "ratio_per_mps", "velocity_sigma_mps"})
        CHECK(j.contains(key));
    const double c = 299792458.0, T = 1.5e-3, f = 30e6, pi = 3.14159265358979323846;
    CHECK(j["k"].get<long>() == 45000);
    CHECK(j["l"].get<long>() == 45001);
    CHECK(j["illumination_hz"].get<double>() == doctest::Approx(f).epsilon(1e-15));
    CHECK(j["heterodyne_hz"].get<double>() == doctest::Approx(45001 / T).epsilon(1e-15));
    CHECK(j["unambiguous_range_m"].get<double>() == doctest::Approx(c / (2 * f)).epsilon(1e-14));
    // r ~ -dw / D with dw = 2 v w_g / c and D = 2 pi / T
    CHECK(j["ratio_per_mps"].get<double>() ==
          doctest::Approx(-(2 * 2 * pi * f / c) / (2 * pi / T)).epsilon(1e-12));
    // sigma_r = sqrt(2 E) / E, times c (l - k) / (2 f T)
    CHECK(j["velocity_sigma_mps"].get<double>() ==
          doctest::Approx(std::sqrt(2e5) / 1e5 * c / (2 * f * T)).epsilon(1e-12));
    // the same in plain text, and a frequency that snaps to k / T
    const auto t = run_tool("design --frequency 30.0001MHz --exposure 1.5ms");
    CHECK(t.status == 0);
    CHECK(t.out.find("k = 45000") != std::string::npos);
}

TEST_CASE("simulate, info and reconstruct: a complete result folder and the error table") {
    const fs::path cap = small_capture(), res = work_dir() / "target-result";
    auto r = run_tool("info " + quoted(cap.string()));
    CHECK(r.status == 0);
    CHECK(r.out.find("valid: yes") != std::string::npos);
    CHECK(r.out.find("auto estimator: quadrature") != std::string::npos);
    r = run_tool("reconstruct " + quoted(cap.string()) + " --out " + quoted(res.string()));
    REQUIRE(r.status == 0);
    CHECK(r.out.find("velocity [m/s]") != std::string::npos);
    const auto folder = dtof::io::read_result(res);
    CHECK(folder.maps.width() == 160);
    const auto& e = folder.info["errors"];
    CHECK(e["velocity_mps"]["p95_abs"].get<double>() < 1e-3);
    CHECK(e["depth_m"]["p95_abs"].get<double>() < 1e-4);
    CHECK(e["valid_fraction"].get<double>() > 0.9);
    CHECK(folder.info["estimator"]["used"] == "quadrature");
    CHECK(folder.info["pixels"]["invalid"].contains("saturated"));
    // reason.npy holds one code per pixel, and its counts are result.json's
    REQUIRE(folder.maps.reason.size() == folder.maps.velocity_mps.size());
    REQUIRE(folder.maps.velocity_sigma_mps.size() == folder.maps.velocity_mps.size());
    std::size_t ok = 0, saturated = 0;
    for (std::size_t i = 0; i < folder.maps.reason.size(); ++i) {
        ok += folder.maps.reason[i] == 0;
        saturated += folder.maps.reason[i] == 2;
        CHECK((folder.maps.reason[i] == 0) == std::isfinite(folder.maps.velocity_mps[i]));
    }
    CHECK(ok == folder.info["pixels"]["valid"].get<std::size_t>());
    CHECK(saturated == folder.info["pixels"]["invalid"]["saturated"].get<std::size_t>());
    CHECK(folder.info["noise"]["source"] == "exact"); // the small capture is noise-free

    // a folder that is not a result folder is not overwritten, and is left as it was
    const fs::path other = work_dir() / "precious";
    fs::create_directories(other);
    std::ofstream(other / "notes.txt") << "keep me";
    r = run_tool("reconstruct " + quoted(cap.string()) + " --out " + quoted(other.string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
    CHECK(slurp(other / "notes.txt") == "keep me");
    CHECK_FALSE(fs::exists(other / "result.json"));
    // an earlier result folder is replaced
    r = run_tool("reconstruct " + quoted(cap.string()) + " --out " + quoted(res.string()) +
                 " --estimator fit --quiet");
    CHECK(r.status == 0);
    CHECK(r.out.empty());
    CHECK(r.err.empty()); // --quiet: no progress either
    CHECK(dtof::io::read_result(res).info["estimator"]["used"] == "fit");
    // an existing capture is not replaced without --overwrite
    r = run_tool("simulate --scene wall --preset pmd19k --out " + quoted(cap.string()));
    CHECK(r.status == 1);
    CHECK(lines(r.err) == 1);
}

TEST_CASE("--help and --version exit with 0") {
    auto r = run_tool("--help");
    CHECK(r.status == 0);
    CHECK(r.out.find("simulate") != std::string::npos);
    r = run_tool("reconstruct --help");
    CHECK(r.status == 0);
    CHECK(r.out.find("--estimator") != std::string::npos);
    r = run_tool("--version");
    CHECK(r.status == 0);
}
