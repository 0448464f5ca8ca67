#include <doctest/doctest.h>

#include <cmath>
#include <dtof/core/core.hpp>
#include <dtof/estimate/estimate.hpp>
#include <dtof/model/model.hpp>
#include <random>
#include <vector>

using namespace dtof;

// Monte Carlo with Gaussian noise on A - B: estimator variance against the
// Cramer-Rao bound of the same plan, subframes and noise level.
namespace {
constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();
const double fg = plan.illumination_hz(), fh = plan.heterodyne_hz(), T = plan.exposure_s();
const auto model = sinusoidal_model(plan, 1e5 / (0.5 * T)); // |m| ~ 1e5 electrons at best phase
constexpr double sigma = 447.0;                                 // sqrt(2e5): Poisson of 1e5 per bucket
constexpr double v_true = 20.0;
constexpr int trials = 4000;

double variance(const std::vector<double>& x) {
    double mean = 0, var = 0;
    for (double v : x) mean += v;
    mean /= static_cast<double>(x.size());
    for (double v : x) var += (v - mean) * (v - mean);
    return var / static_cast<double>(x.size() - 1);
}
} // namespace

TEST_CASE("quadrature velocity variance is within 10 % of its Cramer-Rao bound at every depth") {
    const std::vector<exposure_window> subs{{fh, 0, 0, T}, {fh, pi / 2, 0, T}, {fg, 0, 0, T}, {fg, pi / 2, 0, T}};
    const pixel_model<sinusoid, sinusoid> pm(model, subs, 0.0);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, sigma);
    double lo = 1e9, hi = 0;
    for (double d : {0.2, 0.9, 1.25, 1.9, 2.5, 3.7, 4.6}) {
        const auto s = received_light::colocated(1.0, 0.0, d, v_true, 0.0);
        std::vector<double> clean;
        for (const auto& w : subs) clean.push_back(model.difference(w, s));
        std::vector<double> est;
        for (int t = 0; t < trials; ++t)
            est.push_back(quadrature_velocity(plan, clean[0] + noise(rng), clean[1] + noise(rng), clean[2] + noise(rng),
                                              clean[3] + noise(rng)));
        const pixel_parameters truth{1.0, phase_of_depth(plan, d), plan.doppler_shift(v_true)};
        const double bound = cramer_rao_bound(pm, truth, sigma).velocity_mps;
        const double ratio = variance(est) / (bound * bound);
        INFO("d=" << d << " bound=" << bound << " m/s, variance/CRLB=" << ratio);
        CHECK(ratio > 0.9);
        CHECK(ratio < 1.1);
        lo = std::min(lo, bound);
        hi = std::max(hi, bound);
    }
    MESSAGE("quadrature CRLB over depth: " << lo << " .. " << hi << " m/s");
    CHECK(hi / lo < 1.01); // depth-independent precision
}

TEST_CASE("the 3-subframe ratio follows its own depth-dependent bound") {
    const std::vector<exposure_window> subs{{fh, 0, 0, T}, {fg, 0, 0, T}, {fg, pi / 2, 0, T}};
    const pixel_model<sinusoid, sinusoid> pm(model, subs, 0.0);
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, sigma);
    std::vector<double> bounds;
    // phases X = phi(t_mid) of 0.1, 0.8 and 1.25 rad: cos X from 0.995 to 0.32
    for (double X : {0.1, 0.8, 1.25}) {
        const double phi_ref = X + plan.doppler_shift(v_true) * T / 2; // phase at t = 0
        const double d = phi_ref * speed_of_light / (2 * plan.illumination_rad_s());
        const auto s = received_light::colocated(1.0, 0.0, d, v_true, 0.0);
        const double h = model.difference(subs[0], s), m = model.difference(subs[1], s);
        std::vector<double> est;
        for (int t = 0; t < trials; ++t) est.push_back(velocity_of_ratio(plan, (h + noise(rng)) / (m + noise(rng))));
        const double bound = cramer_rao_bound(pm, {1.0, phi_ref, plan.doppler_shift(v_true)}, sigma).velocity_mps;
        const double ratio = variance(est) / (bound * bound);
        INFO("X=" << X << " bound=" << bound << " m/s, variance/CRLB=" << ratio);
        CHECK(ratio > 0.9);
        CHECK(ratio < 1.1);
        bounds.push_back(bound);
    }
    MESSAGE("3-subframe CRLB at cos X = 0.995, 0.70, 0.32: " << bounds[0] << ", " << bounds[1] << ", " << bounds[2] << " m/s");
    CHECK(bounds[2] / bounds[0] > 3.0); // precision depends on depth
}

TEST_CASE("the bound at the best phase matches model.md's physical limit") {
    // model.md: sigma_v ~ sigma_r c (l - k) / (2 f_g T), sigma_r ~ sigma / |m|
    const std::vector<exposure_window> subs{{fh, 0, 0, T}, {fg, 0, 0, T}, {fg, pi / 2, 0, T}};
    const pixel_model<sinusoid, sinusoid> pm(model, subs, 0.0);
    const double best = cramer_rao_bound(pm, {1.0, 0.0, 0.0}, sigma).velocity_mps;
    const double m = 0.5 * T * model.electrons_per_unit; // a T / 2 at cos X = 1
    const double limit = sigma / m * speed_of_light / (2 * fg * T);
    CHECK(best == doctest::Approx(limit).epsilon(0.01));
    CHECK(plan.velocity_sigma_mps(1e5) == doctest::Approx(best).epsilon(0.01));
}
