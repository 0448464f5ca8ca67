// The tabulated fit (fast_fit.hpp) against the reference fit (fit.hpp) it
// replaces in the pipeline, and its tables against the forward model.
#include <doctest/doctest.h>

#include <cmath>
#include <dtof/core/core.hpp>
#include <dtof/estimate/estimate.hpp>
#include <dtof/model/model.hpp>
#include <random>
#include <vector>

using namespace dtof;

namespace {
constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();
const double fg = plan.illumination_hz(), fh = plan.heterodyne_hz(), T = plan.exposure_s();
const double range = plan.unambiguous_range_m();
const double electrons = 1e5 / (0.5 * T);

double depth_error(double a, double b) {
    const double e = std::fabs(a - b);
    return std::min(e, range - e);
}

struct agreement {
    int pixels = 0, same_status = 0, ambiguous = 0, ok = 0;
    double worst_velocity = 0.0, worst_depth = 0.0; ///< between the two fits, both ok
    double worst_truth = 0.0; ///< relative velocity error of the tabulated fit, noise-free
};

/// Random pixels (depth over the whole range, speed within 95 % of the
/// limit), fitted by both; ambient light 0.5 of the amplitude, as a camera sees.
template <class Model>
agreement compare(const Model& model, const std::vector<exposure_window>& subs, double t_ref,
                  double max_speed, double noise, int pixels, unsigned seed,
                  double speed_span = 0.95) {
    const fit_options o{.max_speed_mps = max_speed, .noise_sigma = noise};
    const pixel_fitter reference(model, subs, t_ref, o);
    const tabulated_fitter fast(model, subs, t_ref, o);
    REQUIRE(fast.tabulated());
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> z(0.0, 1.0);
    agreement a;
    for (int i = 0; i < pixels; ++i) {
        const double d = range * u(rng), v = (2.0 * u(rng) - 1.0) * speed_span * max_speed;
        const auto light = received_light::colocated(1.0, 0.5, d, v, t_ref);
        std::vector<double> y;
        for (const auto& w : subs)
            y.push_back(model.difference(w, light) + noise * z(rng));
        const fit_result r = reference.fit(y), f = fast.fit(y);
        ++a.pixels;
        if (r.status != f.status) continue;
        ++a.same_status;
        if (f.status == fit_status::ambiguous) ++a.ambiguous;
        if (f.status != fit_status::ok) continue;
        ++a.ok;
        a.worst_velocity = std::max(a.worst_velocity, std::fabs(r.velocity_mps - f.velocity_mps));
        a.worst_depth = std::max(a.worst_depth, depth_error(r.depth_m, f.depth_m));
        if (noise == 0.0)
            a.worst_truth = std::max(a.worst_truth,
                                     std::fabs(f.velocity_mps - v) / std::max(std::fabs(v), 1.0));
    }
    MESSAGE(a.same_status << " of " << a.pixels << " pixels with the reference's status (" << a.ok
                          << " ok, " << a.ambiguous << " ambiguous); worst difference "
                          << a.worst_velocity << " m/s, " << a.worst_depth << " m");
    return a;
}

const std::vector<exposure_window> paper_sequential{
    {fh, 0, 0, T}, {fg, 0, 3e-3, T}, {fg, pi / 2, 6e-3, T}};
const std::vector<exposure_window> quadrature_sequential{
    {fh, 0, 0, T}, {fh, pi / 2, 3e-3, T}, {fg, 0, 6e-3, T}, {fg, pi / 2, 9e-3, T}};
/// Known, unequal harmonics on both sides (test_fit.cpp's model).
measurement_model<harmonic_signal<3>, harmonic_signal<5>> harmonic_model() {
    auto sensor = square_wave<3>();
    sensor.coefficients[2] = {0.12, 0.3};
    auto light = triangle_wave<5>(1.0);
    light.coefficients[1] = {0.05, -0.7};
    return {fg, T, sensor, light, electrons};
}
} // namespace

TEST_CASE("the tables reproduce the forward model and its gradient between their nodes") {
    const auto model = harmonic_model();
    const pixel_model exact(model, quadrature_sequential, 4.5e-3);
    const double dw_max = 2.0 * two_pi * fg * 120.0 / speed_of_light;
    const tabulated_pixel_model table(exact, dw_max);
    CHECK(table.exact());
    CHECK(table.table_error() < 1e-9);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double worst = 0.0, worst_gradient = 0.0, scale = 0.0;
    for (int i = 0; i < 500; ++i) {
        const pixel_parameters p{0.5 + u(rng), two_pi * u(rng), (2.0 * u(rng) - 1.0) * dw_max};
        for (std::size_t j = 0; j < exact.size(); ++j) {
            const double e = exact.predict(j, p);
            scale = std::max(scale, std::fabs(e) / p.amplitude);
            worst = std::max(worst, std::fabs(table.predict(j, p) - e) / p.amplitude);
            // against the forward model's central differences (truncation ~1e-10); the dw
            // row relative to the signal times a lever arm of 10 ms
            const auto g = exact.gradient(j, p, e), t = table.gradient(j, p, e);
            worst_gradient = std::max({worst_gradient, std::fabs(g[0] - t[0]),
                                       std::fabs(g[1] - t[1]) / p.amplitude,
                                       std::fabs(g[2] - t[2]) / (p.amplitude * 1e-2)});
        }
    }
    MESSAGE("table error " << worst / scale << " of the signal, gradient "
                           << worst_gradient / scale);
    CHECK(worst / scale < 1e-9);
    CHECK(worst_gradient / scale < 1e-6);
}

TEST_CASE("tabulated fit: the reference's decisions on random pixels, ambiguous ones included") {
    const auto model = sinusoidal_model(plan, electrons);
    SUBCASE("4-subframe quadrature plan, 3 ms apart, noise-free") {
        const auto a = compare(model, quadrature_sequential, 0.0, 120.0, 0.0, 1500, 1);
        CHECK(a.same_status == a.pixels);
        CHECK(a.ok > a.pixels * 9 / 10);
        CHECK(a.worst_truth < 1e-5);
        CHECK(a.worst_velocity < 1e-6);
    }
    SUBCASE("the paper's 3-subframe plan, 3 ms apart: a third of the pixels ambiguous") {
        const auto a = compare(model, paper_sequential, 0.0, 120.0, 0.0, 1500, 2);
        CHECK(a.same_status == a.pixels);
        CHECK(a.ambiguous > a.pixels / 5);
        CHECK(a.worst_truth < 1e-5);
        CHECK(a.worst_velocity < 1e-6);
        CHECK(a.worst_depth < 1e-8);
    }
    SUBCASE("the paper's plan with noise (sigma 300 electrons, homodyne ~1e5)") {
        const auto a = compare(model, paper_sequential, 0.0, 120.0, 300.0, 1500, 3);
        CHECK(a.same_status == a.pixels);
        CHECK(a.worst_velocity < 1e-6);
    }
    SUBCASE("1/60 s apart: most pixels ambiguous") {
        const double dt = 0.0165;
        const auto a = compare(model, {{fh, 0, 0, T}, {fg, 0, dt, T}, {fg, pi / 2, 2 * dt, T}}, 0.0,
                               100.0, 0.0, 400, 4);
        CHECK(a.same_status == a.pixels);
        CHECK(a.ambiguous > a.pixels / 2);
    }
    SUBCASE("two pairs exposed together (a checkerboard's timing), noisy") {
        const auto a = compare(
            model, {{fh, 0, 0, T}, {fh, pi / 2, 0, T}, {fg, 0, 2e-3, T}, {fg, pi / 2, 2e-3, T}},
            0.0, 150.0, 300.0, 1500, 5);
        CHECK(a.same_status == a.pixels);
        CHECK(a.worst_velocity < 1e-5);
    }
}

TEST_CASE("speeds up to and beyond the admissible range: the minima at the grid's ends") {
    // Pixels faster than max_speed put profile minima at the ends of the grid,
    // whose profile falls outwards: the reference's refinement leaves the range.
    const auto model = sinusoidal_model(plan, electrons);
    for (double noise : {0.0, 300.0}) {
        CAPTURE(noise);
        const auto a = compare(model, quadrature_sequential, 0.0, 60.0, noise, 600, 9, 1.3);
        CHECK(a.same_status == a.pixels);
        CHECK(a.ok > a.pixels / 2);
        CHECK(a.ok < a.pixels * 9 / 10); // some pixels are out of range, so not ok
        const auto b = compare(model, paper_sequential, 0.0, 60.0, noise, 600, 10, 1.3);
        CHECK(b.same_status == b.pixels);
    }
}

TEST_CASE("a sinusoidal model is refined in dw alone: Newton's steps on the profile") {
    // The tables of a sinusoid hold the fundamental alone (the DFT's rounding in
    // the DC order is not a harmonic), so the profile refinement applies, and
    // converges quadratically where Levenberg-Marquardt needs about seven steps.
    const auto model = sinusoidal_model(plan, electrons);
    const fit_options o{.max_speed_mps = 120.0};
    const pixel_fitter reference(model, quadrature_sequential, 0.0, o);
    const tabulated_fitter fast(model, quadrature_sequential, 0.0, o);
    REQUIRE(fast.model().orders() == std::vector<std::size_t>{1});
    int fast_steps = 0, reference_steps = 0, ok = 0;
    for (double d : {0.4, 1.7, 3.3, 4.6})
        for (double v : {-80.0, -3.0, 0.0, 20.0, 95.0}) {
            const auto light = received_light::colocated(1.0, 0.5, d, v, 0.0);
            std::vector<double> y;
            for (const auto& w : quadrature_sequential)
                y.push_back(model.difference(w, light));
            const fit_result r = reference.fit(y), f = fast.fit(y);
            REQUIRE(r.status == fit_status::ok);
            REQUIRE(f.status == fit_status::ok);
            CHECK(f.velocity_mps == doctest::Approx(v).epsilon(1e-8).scale(1.0));
            fast_steps += f.iterations;
            reference_steps += r.iterations;
            ++ok;
        }
    MESSAGE("iterations per pixel: Newton on the profile "
            << double(fast_steps) / ok << ", reference " << double(reference_steps) / ok);
    CHECK(fast_steps <= 4 * ok);
    CHECK(reference_steps >= 6 * ok);
}

TEST_CASE("tabulated fit with known harmonics: the reference's decisions and values") {
    const auto model = harmonic_model();
    for (double noise : {0.0, 300.0}) {
        CAPTURE(noise);
        const auto a = compare(model, quadrature_sequential, 4.5e-3, 120.0, noise, 400, 6);
        CHECK(a.same_status == a.pixels);
        CHECK(a.worst_velocity < 1e-5);
        if (noise == 0.0) CHECK(a.worst_truth < 1e-5);
    }
}

TEST_CASE("square waves on both sides: the same candidates, so the same decisions") {
    // Five harmonics of 1/n: the fundamental's profile misplaces the minima,
    // which only the reference's seeds (its grid, point for point) reproduce.
    const measurement_model<harmonic_signal<5>, harmonic_signal<5>> model{
        fg, T, square_wave<5>(), square_wave<5>(0.5), electrons};
    const auto a = compare(model, paper_sequential, 0.0, 150.0, 0.0, 800, 8);
    CHECK(a.same_status == a.pixels);
    CHECK(a.worst_velocity < 1e-6);
}

TEST_CASE("the sigma of the tabulated fit is the reference's") {
    const auto model = sinusoidal_model(plan, electrons);
    const fit_options o{.max_speed_mps = 120.0, .noise_sigma = 300.0};
    const tabulated_fitter fast(model, quadrature_sequential, 0.0, o);
    const std::vector<double> noise{300.0, 310.0, 290.0, 305.0};
    for (double v : {-90.0, 0.0, 45.0})
        for (double d : {0.6, 2.9}) {
            const pixel_parameters p{1.0, 2.0 * two_pi * fg * d / speed_of_light,
                                     2.0 * two_pi * fg * v / speed_of_light};
            const estimate_sigma r = fit_sigma(fast.reference().model(), p, noise);
            const estimate_sigma f = fast.sigma(p, noise);
            CHECK(f.velocity_mps == doctest::Approx(r.velocity_mps).epsilon(1e-6));
            CHECK(f.depth_m == doctest::Approx(r.depth_m).epsilon(1e-6));
        }
}

TEST_CASE("options.tabulated = false sends every pixel through the reference") {
    const auto model = sinusoidal_model(plan, electrons);
    const tabulated_fitter fitter(model, paper_sequential, 0.0,
                                  {.max_speed_mps = 120.0, .tabulated = false});
    CHECK_FALSE(fitter.tabulated());
    const auto light = received_light::colocated(1.0, 0.5, 1.3, 10.0, 0.0);
    std::vector<double> y;
    for (const auto& w : paper_sequential)
        y.push_back(model.difference(w, light));
    const fit_result r = fitter.reference().fit(y), f = fitter.fit(y);
    CHECK(f.status == r.status);
    CHECK(f.velocity_mps == r.velocity_mps);
    CHECK(f.alternative_velocity_mps == r.alternative_velocity_mps);
}
