#include <doctest/doctest.h>

#include <cmath>
#include <dtof/core/plan.hpp>
#include <string>

using namespace dtof;

TEST_CASE("design snaps to k / T and derives the paper's 30 MHz / 1.5 ms plan") {
    constexpr frequency_plan p = design<mhz(30), ms(1.5)>();
    static_assert(p.k == 45000 && p.l == 45001 && p.exposure_ps == 1'500'000'000);
    CHECK(p.illumination_hz() == doctest::Approx(30e6).epsilon(1e-15));
    CHECK(p.heterodyne_hz() == doctest::Approx(30e6 + 1.0 / 1.5e-3).epsilon(1e-15));
    CHECK(p.beat_rad_s() == doctest::Approx(2 * M_PI / 1.5e-3).epsilon(1e-15));
    // c / (2 f_g) by hand: 299792458 / 6e7
    CHECK(p.unambiguous_range_m() == doctest::Approx(4.99654096666).epsilon(1e-10));
    // dw per m/s = 2 w_g / c = 4 pi 3e7 / 299792458
    CHECK(p.doppler_shift_per_mps() == doctest::Approx(1.2575070).epsilon(1e-7));
    // dr/dv = -(2 w_g / c) / D = -2 f_g T / c = -9e4 / 299792458
    CHECK(p.ratio_per_mps() == doctest::Approx(-3.0020767e-4).epsilon(1e-7));
    // model.md: ~15 m/s per raw pixel with 1e5 electrons per bucket
    CHECK(p.velocity_sigma_mps(1e5) == doctest::Approx(14.897).epsilon(1e-3));
}

TEST_CASE("the linear formula errs by 1 % at the reported speed") {
    constexpr frequency_plan p = design<mhz(30), ms(1.5)>();
    const double v = p.linear_error_speed_mps(0.01);
    // independent: r = -dw/(D - dw); linear dw_lin = -r D; error (dw_lin - dw) / dw
    const double D = 2 * M_PI / 1.5e-3;
    const double dw = 2 * v * 2 * M_PI * 30e6 / 299792458.0;
    const double r = -dw / (D - dw);
    CHECK(std::fabs((-r * D - dw) / dw) == doctest::Approx(0.01).epsilon(1e-9));
    CHECK(v == doctest::Approx(32.98).epsilon(1e-3));
}

TEST_CASE("other offsets and snapped frequencies") {
    constexpr frequency_plan p = design<mhz(20.0001), ms(2), 2>();
    static_assert(p.k == 40000 && p.l == 40002);
    CHECK(p.illumination_hz() == doctest::Approx(20e6).epsilon(1e-15));
    constexpr frequency_plan q = design<mhz(30), ms(1.5), -1>();
    static_assert(q.l == 44999 && q.ratio_per_mps() > 0);
    constexpr frequency_plan e = exact_plan<hz(30e6), hz(30e6 + 2000.0), ms(1.5)>();
    static_assert(e.offset() == 3);
}

TEST_CASE("run-time plans give the same answers as compile-time ones") {
    constexpr frequency_plan ct = design<mhz(30), ms(1.5)>();
    CHECK(make_plan(30e6, 1.5e-3) == ct);
    CHECK(plan_from_frequencies(30e6, 30000666.666666668, 0.0015) == ct);
}

namespace {
std::string plan_message(double fg, double fh, double T) {
    try {
        (void)plan_from_frequencies(fg, fh, T);
    } catch (const plan_error& e) {
        return e.what();
    }
    return "";
}
std::string design_message(double f, double T, std::int64_t offset, double tol = 1e-4) {
    try {
        (void)make_plan(f, T, offset, tol);
    } catch (const plan_error& e) {
        return e.what();
    }
    return "";
}
} // namespace

TEST_CASE("run-time validation names each failure mode") {
    CHECK(plan_message(30e6, 30000666.666666668, 0.0015).empty());
    CHECK(plan_message(30e6 + 100.0, 30000666.666666668, 0.0015).find("(k = f_g T) is not an integer") != std::string::npos);
    CHECK(plan_message(30e6, 30000700.0, 0.0015).find("l = f_h T) is not an integer") != std::string::npos);
    CHECK(plan_message(30e6, 30e6, 0.0015).find("k == l") != std::string::npos);
    CHECK(plan_message(30e6, 30e6 + 20.0 / 0.0015, 0.0015).find("offset |l - k| must be between 1 and 16") != std::string::npos);
    CHECK(plan_message(30e6, 30e6, -1.0).find("exposure must be a positive") != std::string::npos);
    CHECK(plan_message(NAN, 30e6, 0.0015).find("frequencies must be positive") != std::string::npos);
    CHECK(design_message(30e6, 0.0015, 0).find("k == l") != std::string::npos);
    CHECK(design_message(30e6, 0.0015, 17).find("between 1 and 16") != std::string::npos);
    CHECK(design_message(30.0003e6, 0.0015, 1, 1e-6).find("not close to an integer multiple") != std::string::npos);
    CHECK(design_message(100.0, 0.001, 1).find("less than one modulation period") != std::string::npos);
    CHECK_THROWS_AS((void)make_plan(30e6, 0.0, 1), plan_error);
}
