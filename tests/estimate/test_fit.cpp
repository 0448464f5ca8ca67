#include <doctest/doctest.h>

#include <cmath>
#include <dtof/core/core.hpp>
#include <dtof/estimate/estimate.hpp>
#include <dtof/model/model.hpp>
#include <vector>

using namespace dtof;

namespace {
constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();
const double fg = plan.illumination_hz(), fh = plan.heterodyne_hz(), T = plan.exposure_s();
const double range = plan.unambiguous_range_m();

template <class M>
std::vector<double> measure(const M& model, const std::vector<exposure_window>& subs, double d,
                            double v, double t_ref) {
    std::vector<double> y;
    const auto s = received_light::colocated(1.0, 0.5, d, v, t_ref);
    for (const auto& w : subs)
        y.push_back(model.difference(w, s));
    return y;
}
double depth_error(double a, double b) {
    const double e = std::fabs(a - b);
    return std::min(e, range - e);
}
} // namespace

TEST_CASE("4-subframe quadrature plan 3 ms apart: the fit is exact where the plain ratio is not") {
    const auto model = sinusoidal_model(plan, 1e5 / (0.5 * T));
    // heterodyne and homodyne, each at psi = 0 and pi/2, one after another
    const std::vector<exposure_window> subs{
        {fh, 0, 0, T}, {fh, pi / 2, 3e-3, T}, {fg, 0, 6e-3, T}, {fg, pi / 2, 9e-3, T}};
    const pixel_fitter fitter(model, subs, 0.0, {.max_speed_mps = 120.0});
    double worst_v = 0, worst_d = 0, worst_plain = 0;
    int not_ok = 0;
    for (int i = 0; i < 36; ++i) {
        const double d = range * (i + 0.3) / 36.0;
        for (double v = -100.0; v <= 100.0; v += 12.5) {
            const auto y = measure(model, subs, d, v, 0.0);
            const fit_result r = fitter.fit(y);
            if (r.status != fit_status::ok) {
                ++not_ok;
                continue;
            }
            worst_v =
                std::max(worst_v, std::fabs(r.velocity_mps - v) / std::max(std::fabs(v), 1.0));
            worst_d = std::max(worst_d, depth_error(r.depth_m, d) / d);
            if (std::fabs(v) == 100.0) // the plain ratio of the psi = 0 pair, 6 ms apart
                worst_plain = std::max(worst_plain,
                                       std::fabs(velocity_of_ratio(plan, y[0] / y[2]) - v) / 100.0);
        }
    }
    MESSAGE("fit: worst relative velocity error " << worst_v << ", depth " << worst_d
                                                  << "; plain ratio at 100 m/s: " << worst_plain);
    CHECK(not_ok == 0);
    CHECK(worst_v < 1e-4);
    CHECK(worst_d < 1e-4);
    CHECK(worst_plain > 0.10);
}

TEST_CASE(
    "the paper's 3-subframe plan one after another is ambiguous at some depths, and says so") {
    const auto model = sinusoidal_model(plan, 1e5 / (0.5 * T));
    const std::vector<exposure_window> subs{{fh, 0, 0, T}, {fg, 0, 3e-3, T}, {fg, pi / 2, 6e-3, T}};
    const pixel_fitter fitter(model, subs, 0.0, {.max_speed_mps = 120.0});
    // model.md: 1.3 m at 10 m/s is also explained exactly by about -14.5 m/s
    const fit_result r = fitter.fit(measure(model, subs, 1.3, 10.0, 0.0));
    CHECK(r.status == fit_status::ambiguous);
    CHECK(r.solutions >= 2);
    const bool alt_is_other = std::fabs(r.alternative_velocity_mps + 14.5) < 0.1 ||
                              std::fabs(r.velocity_mps + 14.5) < 0.1;
    CHECK(alt_is_other);
    // Over a sweep: every pixel is either marked ambiguous or correct.
    int ambiguous = 0, total = 0, wrong = 0;
    for (int i = 0; i < 30; ++i) {
        const double d = range * (i + 0.5) / 30.0;
        for (double v = -100.0; v <= 100.0; v += 10.0) {
            const fit_result f = fitter.fit(measure(model, subs, d, v, 0.0));
            ++total;
            if (f.status == fit_status::ambiguous) {
                ++ambiguous;
                continue;
            }
            const bool right =
                f.status == fit_status::ok &&
                std::fabs(f.velocity_mps - v) <= 1e-4 * std::max(std::fabs(v), 1.0) &&
                depth_error(f.depth_m, d) <= 1e-4 * d;
            if (!right) ++wrong;
        }
    }
    MESSAGE(ambiguous << " of " << total << " pixels ambiguous, " << wrong << " wrong");
    CHECK(wrong == 0);
    CHECK(ambiguous > total / 10);
    CHECK(ambiguous < total);
}

TEST_CASE("1/60 s apart, most pixels of the 3-subframe plan are ambiguous") {
    const auto model = sinusoidal_model(plan, 1e5 / (0.5 * T));
    const double dt = 0.0165; // 1/60 s rounded to a multiple of 1/(f_h - f_g) = 1.5 ms
    const std::vector<exposure_window> subs{{fh, 0, 0, T}, {fg, 0, dt, T}, {fg, pi / 2, 2 * dt, T}};
    const pixel_fitter fitter(model, subs, 0.0, {.max_speed_mps = 100.0});
    int ambiguous = 0, total = 0, wrong = 0;
    for (int i = 0; i < 12; ++i)
        for (double v = -90.0; v <= 90.0; v += 15.0) {
            const double d = range * (i + 0.5) / 12.0;
            const fit_result f = fitter.fit(measure(model, subs, d, v, 0.0));
            ++total;
            if (f.status == fit_status::ambiguous)
                ++ambiguous;
            else if (std::fabs(f.velocity_mps - v) > 1e-4 * std::max(std::fabs(v), 1.0))
                ++wrong;
        }
    MESSAGE(ambiguous << " of " << total << " ambiguous at 1/60 s");
    CHECK(wrong == 0);
    CHECK(ambiguous > total / 2);
}

TEST_CASE("the fit uses known harmonic coefficients") {
    auto sensor = square_wave<3>();
    sensor.coefficients[2] = {0.12, 0.3};
    auto light = triangle_wave<5>(1.0);
    light.coefficients[1] = {0.05, -0.7};
    const measurement_model<harmonic_signal<3>, harmonic_signal<5>> model{fg, T, sensor, light,
                                                                          1e5 / (0.5 * T)};
    const std::vector<exposure_window> subs{
        {fh, 0, 0, T}, {fh, pi / 2, 3e-3, T}, {fg, 0, 6e-3, T}, {fg, pi / 2, 9e-3, T}};
    const pixel_fitter fitter(model, subs, 4.5e-3, {.max_speed_mps = 120.0});
    for (double d : {0.4, 1.9, 3.3, 4.7})
        for (double v : {-80.0, -3.0, 0.0, 25.0, 99.0}) {
            const fit_result f = fitter.fit(measure(model, subs, d, v, 4.5e-3));
            INFO("d=" << d << " v=" << v);
            CHECK(f.status == fit_status::ok);
            CHECK(std::fabs(f.velocity_mps - v) <= 1e-4 * std::max(std::fabs(v), 1.0));
            CHECK(depth_error(f.depth_m, d) <= 1e-4 * d);
            CHECK(f.amplitude == doctest::Approx(1.0).epsilon(1e-6));
        }
}

TEST_CASE("fit input errors and empty pixels") {
    const auto model = sinusoidal_model(plan);
    const std::vector<exposure_window> subs{{fh, 0, 0, T}, {fg, 0, 0, T}, {fg, pi / 2, 0, T}};
    const pixel_fitter fitter(model, subs, 0.0);
    CHECK(fitter.fit(std::vector<double>{0, 0, 0}).status == fit_status::no_signal);
    CHECK(fitter.fit(std::vector<double>{1, NAN, 0}).status == fit_status::no_signal);
    CHECK_THROWS_WITH_AS(fitter.fit(std::vector<double>{1, 2}),
                         doctest::Contains("2 measurements for 3 subframes"), domain_error);
    const std::vector<exposure_window> two{{fh, 0, 0, T}, {fg, 0, 0, T}};
    CHECK_THROWS_WITH_AS(pixel_fitter(model, two, 0.0), doctest::Contains("need 3 or more"),
                         domain_error);
    // simultaneous 3-subframe plan: unique, and equal to the closed forms
    const fit_result f = fitter.fit(measure(model, subs, 2.2, 33.0, 0.0));
    CHECK(f.status == fit_status::ok);
    CHECK(f.velocity_mps == doctest::Approx(33.0).epsilon(1e-9));
    CHECK(f.iterations >= 1);
}
