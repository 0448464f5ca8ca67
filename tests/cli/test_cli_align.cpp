// `dtof reconstruct --align` and `--denoise`, run as a program: what
// result.json records, the errors against the simulator's truth without and
// with each, and a capture that cannot be aligned.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "dtof/io/result.hpp"

#include "tool_runner.hpp"

namespace fs = std::filesystem;
using namespace cli_test;

namespace {

nlohmann::json result_of(const fs::path& dir) {
    return dtof::io::read_result(dir).info;
}

} // namespace

TEST_CASE("--align: subframes 15 ms apart of a plate sliding sideways") {
    const fs::path cap = work_dir() / "sideways";
    REQUIRE(run_tool("simulate --scene target_sideways --preset pmd19k --noise off "
                     "--supersampling 1 --spacing 15ms --out " +
                     quoted(cap))
                .status == 0);
    // the ratio (the subframes are 10 T apart: phase-synchronous), without and with alignment
    const fs::path plain = work_dir() / "plain", aligned = work_dir() / "aligned";
    auto r = run_tool("reconstruct " + quoted(cap) + " --estimator ratio --out " + quoted(plain));
    REQUIRE(r.status == 0);
    CHECK(r.out.find("aligned") == std::string::npos);
    r = run_tool("reconstruct " + quoted(cap) + " --estimator ratio --align --out " +
                 quoted(aligned));
    REQUIRE(r.status == 0);
    CHECK(r.out.find("aligned onto subframe 0") != std::string::npos);

    const auto a = result_of(aligned), p = result_of(plain);
    CHECK(p["options"]["align"] == false);
    CHECK_FALSE(p.contains("alignment"));
    CHECK(a["options"]["align"] == true);
    CHECK(a["options"]["denoise"] == false);
    REQUIRE(a.contains("alignment"));
    CHECK(a["alignment"]["reference_subframe"] == 0);
    const auto& subs = a["alignment"]["subframes"];
    REQUIRE(subs.size() == 3);
    CHECK(subs[0]["warped"] == false);
    CHECK(subs[1]["warped"] == true);
    CHECK(subs[2]["warped"] == true);
    // the plate at 1.2 m moves 1.5 m/s x 15 ms x 140 px / 1.2 m = 2.6 px per subframe
    CHECK(subs[2]["max_displacement_px"].get<double>() > 4.0);
    CHECK(subs[2]["max_displacement_px"].get<double>() < 8.0);
    CHECK(a["timings_s"].contains("align"));

    const double rmse_plain = p["errors"]["velocity_mps"]["rmse"].get<double>();
    const double rmse_aligned = a["errors"]["velocity_mps"]["rmse"].get<double>();
    const double p95_plain = p["errors"]["velocity_mps"]["p95_abs"].get<double>();
    const double p95_aligned = a["errors"]["velocity_mps"]["p95_abs"].get<double>();
    MESSAGE("target_sideways, ratio: velocity RMSE "
            << rmse_plain << " -> " << rmse_aligned << " m/s, p95 " << p95_plain << " -> "
            << p95_aligned << " m/s, valid " << p["errors"]["valid_fraction"] << " -> "
            << a["errors"]["valid_fraction"]);
    CHECK(rmse_aligned < 0.5 * rmse_plain);
    CHECK(p95_aligned < p95_plain);
    CHECK(a["errors"]["valid_fraction"].get<double>() > 0.9);
}

TEST_CASE("--align without intensity planes is bad data, with one line naming them") {
    const fs::path cap = work_dir() / "dark";
    REQUIRE(run_tool("simulate --scene target --preset pmd19k --noise off --supersampling 1 "
                     "--no-intensity --out " +
                     quoted(cap))
                .status == 0);
    const fs::path res = work_dir() / "dark-result";
    const auto r = run_tool("reconstruct " + quoted(cap) + " --align --out " + quoted(res));
    CHECK(r.status == 1);
    CHECK(r.err.find("intensity") != std::string::npos);
    CHECK(r.err.find('\n') == r.err.size() - 1);
    CHECK_FALSE(fs::exists(res));
}

TEST_CASE("--denoise: the fan with noise, before and after") {
    const fs::path cap = work_dir() / "fan";
    REQUIRE(run_tool("simulate --scene fan --preset pmd19k --plan quadrature --layout dual_sensor "
                     "--simultaneous --supersampling 1 --out " +
                     quoted(cap))
                .status == 0);
    const fs::path res = work_dir() / "fan-denoised";
    const auto r = run_tool("reconstruct " + quoted(cap) + " --denoise --out " + quoted(res));
    REQUIRE(r.status == 0);
    CHECK(r.out.find("denoised velocity and depth by pooling") != std::string::npos);
    CHECK(r.out.find("velocity, raw") != std::string::npos);
    CHECK(r.out.find("velocity, denoised") != std::string::npos);
    const auto j = result_of(res);
    // the sigma maps say which estimate they describe: the pooled one (the default
    // denoiser of the closed forms) has its own
    CHECK(j["sigma_maps"]["describe"].get<std::string>().find("the estimate in velocity.npy") !=
          std::string::npos);
    CHECK(j["options"]["denoise"] == true);
    CHECK(j["options"]["align"] == false);
    REQUIRE(j.contains("denoise"));
    CHECK(j["denoise"]["noise_sigma_mps"].get<double>() > 1.0);
    REQUIRE(j.contains("errors_before_denoise"));
    const double before = j["errors_before_denoise"]["velocity_mps"]["median_abs"].get<double>();
    const double after = j["errors"]["velocity_mps"]["median_abs"].get<double>();
    MESSAGE("noisy fan: velocity median |e| " << before << " -> " << after << " m/s");
    CHECK(after < 0.5 * before);
    // both flags at once: the simultaneous subframes need no warp
    const fs::path both = work_dir() / "fan-both";
    REQUIRE(
        run_tool("reconstruct " + quoted(cap) + " --align --denoise --quiet --out " + quoted(both))
            .status == 0);
    const auto jb = result_of(both);
    CHECK(jb["options"]["align"] == true);
    for (const auto& s : jb["alignment"]["subframes"])
        CHECK(s["warped"] == false);
}

TEST_CASE("--denoiser nlm: the non-local means, whose sigma maps describe the raw estimate") {
    const fs::path cap = work_dir() / "fan-nlm";
    REQUIRE(run_tool("simulate --scene fan --preset pmd19k --plan quadrature --layout dual_sensor "
                     "--simultaneous --supersampling 1 --out " +
                     quoted(cap))
                .status == 0);
    const fs::path res = work_dir() / "fan-nlm-denoised";
    REQUIRE(run_tool("reconstruct " + quoted(cap) + " --denoise --denoiser nlm --quiet --out " +
                     quoted(res))
                .status == 0);
    CHECK(result_of(res)["sigma_maps"]["describe"].get<std::string>().find("before denoising") !=
          std::string::npos);
    // --denoiser without --denoise, or an unknown one, is a usage error
    CHECK(run_tool("reconstruct " + quoted(cap) + " --denoiser nlm --out " + quoted(res) + "-x")
              .status != 0);
    CHECK(run_tool("reconstruct " + quoted(cap) + " --denoise --denoiser box --out " + quoted(res) +
                   "-y")
              .status != 0);
}

TEST_CASE("reconstruct --help lists --align and --denoise") {
    const auto r = run_tool("reconstruct --help");
    CHECK(r.status == 0);
    CHECK(r.out.find("--align") != std::string::npos);
    CHECK(r.out.find("--denoise") != std::string::npos);
    CHECK(r.out.find("--denoiser") != std::string::npos);
}
