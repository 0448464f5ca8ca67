#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <dtof/core/core.hpp>
#include <dtof/estimate/estimate.hpp>
#include <dtof/estimate/uncertainty.hpp>
#include <dtof/model/model.hpp>
#include <limits>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

using namespace dtof;

// The per-pixel sigma of every estimator, checked against independent
// computations only: finite differences of the library's estimator functions,
// Monte Carlo on measurements from the exact forward model, the Cramer-Rao
// bound of crlb.hpp, and model.md's closed-form physical limit.
namespace {
constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();
const double fg = plan.illumination_hz(), fh = plan.heterodyne_hz(), T = plan.exposure_s();
const double range = plan.unambiguous_range_m();
const auto model = sinusoidal_model(plan, 1e5 / (0.5 * T)); // |m| = 1e5 electrons at best phase
constexpr double sigma0 = 100.0; // sigma_v ~ 3.3 m/s at the best phase: high SNR, first order holds
constexpr int trials = 4000;     // std of a sample std: 1 / sqrt(2 * 4000) = 1.1 %

// All subframes start at t0 (a multiple of T: phase-synchronous); depth at t_ref.
struct timing {
    double t0, t_ref;
    double t_mid() const { return t0 + 0.5 * T; }
    double tau() const { return t_mid() - t_ref; }
};
const std::array<timing, 3> timings{{{0.0, 0.0}, {6e-3, 0.0}, {3e-3, 3e-3 + 0.5 * T}}};

struct pixel_truth {
    double v, depth; ///< truth; depth at t_ref, in [0, range)
    double h0, h90, m0, m90;
};

// The noise-free readings of a pixel whose phase at the homodyne midpoint is X.
pixel_truth make_pixel(double X, double v, const timing& t) {
    const double phi_ref = X + plan.doppler_shift(v) * t.tau(); // phi(t_mid) = phi(t_ref) - dw tau
    const double depth = depth_of_phase(plan, wrap_phase(phi_ref));
    const auto s = received_light::colocated(1.0, 0.0, depth, v, t.t_ref);
    auto at = [&](double f, double psi) {
        return model.difference(exposure_window{f, psi, t.t0, T}, s);
    };
    return {v, depth, at(fh, 0), at(fh, pi / 2), at(fg, 0), at(fg, pi / 2)};
}

double depth_error(double est, double truth) {
    return std::remainder(est - truth, range);
}

struct z_stats {
    double sum = 0, sum2 = 0;
    int n = 0;
    void add(double z) {
        sum += z;
        sum2 += z * z;
        ++n;
    }
    double mean() const { return sum / n; }
    double stddev() const { return std::sqrt((sum2 - sum * mean()) / (n - 1)); }
};

bool close(double a, double b, double rel, double abs = 0.0) {
    return std::fabs(a - b) <= rel * std::max(std::fabs(a), std::fabs(b)) + abs;
}

// The estimators as the reconstruction runs them (its per-pixel solve_pixel).
struct estimate {
    double v, depth;
};
estimate ratio_estimate(double h0, double m0, double m90, const timing& t, bool linear) {
    const double r = h0 / m0;
    const double dw = linear ? -r * plan.beat_rad_s() : doppler_shift_of_ratio(plan, r);
    return {plan.velocity_of_shift(dw),
            corrected_depth(plan, homodyne_phase(m0, m90).phase_rad, dw, t.t_mid(), t.t_ref)};
}
estimate exact_ratio_estimate(double h0, double m0, double m90, const timing& t) {
    const double v = velocity_of_ratio(plan, h0 / m0);
    return {v, corrected_depth(plan, homodyne_phase(m0, m90).phase_rad, plan.doppler_shift(v),
                               t.t_mid(), t.t_ref)};
}
estimate quadrature_estimate(double h0, double h90, double m0, double m90, const timing& t) {
    const double dw = doppler_shift_of_ratio(plan, quadrature_ratio(h0, h90, m0, m90));
    return {plan.velocity_of_shift(dw),
            corrected_depth(plan, homodyne_phase(m0, m90).phase_rad, dw, t.t_mid(), t.t_ref)};
}
estimate exact_quadrature_estimate(double h0, double h90, double m0, double m90, const timing& t) {
    const double v = quadrature_velocity(plan, h0, h90, m0, m90);
    return {v, corrected_depth(plan, homodyne_phase(m0, m90).phase_rad, plan.doppler_shift(v),
                               t.t_mid(), t.t_ref)};
}
} // namespace

TEST_CASE("uncertainty: analytic derivatives agree with finite differences of the estimators") {
    // A one-hot sigma makes the function return |d estimate / d input| for that input.
    constexpr double h = 1.0; // [electrons] against |m| ~ 1e4..1e5: truncation ~1e-8 relative
    int checked = 0;
    for (const timing& t : timings)
        for (double X : {0.3, 1.4, 2.6, 4.0, 5.9})
            for (double v : {-90.0, 0.0, 12.0, 85.0}) {
                const pixel_truth p = make_pixel(X, v, t);
                const std::array<double, 4> x{p.h0, p.h90, p.m0, p.m90};
                auto fd = [&](auto f, int j) { // central difference of (v, depth) along input j
                    auto xp = x, xm = x;
                    xp[static_cast<std::size_t>(j)] += h;
                    xm[static_cast<std::size_t>(j)] -= h;
                    const estimate a = f(xp), b = f(xm);
                    return estimate{(a.v - b.v) / (2 * h), depth_error(a.depth, b.depth) / (2 * h)};
                };
                auto ratio = [&](bool lin) {
                    return [&t, lin](const std::array<double, 4>& y) {
                        return ratio_estimate(y[0], y[2], y[3], t, lin);
                    };
                };
                auto exact_ratio = [&](const std::array<double, 4>& y) {
                    return exact_ratio_estimate(y[0], y[2], y[3], t);
                };
                auto quad = [&](const std::array<double, 4>& y) {
                    return quadrature_estimate(y[0], y[1], y[2], y[3], t);
                };
                auto exact_quad = [&](const std::array<double, 4>& y) {
                    return exact_quadrature_estimate(y[0], y[1], y[2], y[3], t);
                };
                // scales for the derivatives that are exactly zero (e.g. velocity vs m90)
                const double sv = 1e-9, sd = 1e-12;
                for (int lin = 0; lin < 2; ++lin)
                    for (int k = 0; k < 3; ++k) { // ratio inputs h0, m0, m90 are x[0], x[2], x[3]
                        std::array<double, 3> one{};
                        one[static_cast<std::size_t>(k)] = 1.0;
                        const int j = k == 0 ? 0 : k + 1;
                        const estimate_sigma s =
                            ratio_sigma(plan, p.h0, p.m0, p.m90, one, t.tau(), lin);
                        const estimate g = fd(ratio(lin != 0), j);
                        INFO("ratio lin=" << lin << " input " << k << " X=" << X << " v=" << v
                                          << " tau=" << t.tau());
                        CHECK(close(s.velocity_mps, std::fabs(g.v), 1e-6, sv));
                        CHECK(close(s.depth_m, std::fabs(g.depth), 1e-6, sd));
                        if (!lin) { // the exact inversion: the same sigma to the sum-frequency
                                    // level
                            const estimate e = fd(exact_ratio, j);
                            CHECK(close(s.velocity_mps, std::fabs(e.v), 1e-4, sv));
                            CHECK(close(s.depth_m, std::fabs(e.depth), 1e-4, sd));
                        }
                        ++checked;
                    }
                for (int j = 0; j < 4; ++j) {
                    std::array<double, 4> one{};
                    one[static_cast<std::size_t>(j)] = 1.0;
                    const estimate_sigma s =
                        quadrature_sigma(plan, p.h0, p.h90, p.m0, p.m90, one, t.tau());
                    const estimate g = fd(quad, j), e = fd(exact_quad, j);
                    INFO("quadrature input " << j << " X=" << X << " v=" << v
                                             << " tau=" << t.tau());
                    CHECK(close(s.velocity_mps, std::fabs(g.v), 1e-6, sv));
                    CHECK(close(s.depth_m, std::fabs(g.depth), 1e-6, sd));
                    CHECK(close(s.velocity_mps, std::fabs(e.v), 1e-4, sv));
                    CHECK(close(s.depth_m, std::fabs(e.depth), 1e-4, sd));
                    ++checked;
                }
                // unequal sigmas combine as a sum of squares of the finite-difference gradient
                const std::array<double, 4> sig{100.0, 50.0, 50.0, 100.0};
                double vv = 0, dd = 0;
                for (int j = 0; j < 4; ++j) {
                    const estimate g = fd(quad, j);
                    vv += std::pow(g.v * sig[static_cast<std::size_t>(j)], 2);
                    dd += std::pow(g.depth * sig[static_cast<std::size_t>(j)], 2);
                }
                const estimate_sigma s =
                    quadrature_sigma(plan, p.h0, p.h90, p.m0, p.m90, sig, t.tau());
                CHECK(close(s.velocity_mps, std::sqrt(vv), 1e-6));
                CHECK(close(s.depth_m, std::sqrt(dd), 1e-6));
            }
    CHECK(checked == 3 * 5 * 4 * 10);
}

TEST_CASE("uncertainty: Monte Carlo z-scores of the closed forms have unit spread") {
    // Per-measurement sigmas: equal, and 0.5x on two inputs (an interpolated
    // checkerboard pixel), in the order (h0, h90, m0, m90).
    const std::array<std::array<double, 4>, 3> sigma_sets{
        {{sigma0, sigma0, sigma0, sigma0},
         {sigma0, 0.5 * sigma0, sigma0, 0.5 * sigma0},
         {0.5 * sigma0, sigma0, 0.5 * sigma0, sigma0}}};
    std::mt19937_64 rng(2024);
    std::normal_distribution<double> unit(0.0, 1.0);
    enum { ratio, exact_ratio, linear, quad, exact_quad, kinds };
    const std::string names[kinds] = {"ratio", "exact ratio", "linear", "quadrature",
                                      "exact quadrature"};
    double lo[kinds], hi[kinds];
    for (int k = 0; k < kinds; ++k)
        lo[k] = 1e9, hi[k] = 0;
    int point = 0;
    for (const timing& t : timings)
        for (double X : {0.3, 1.0, 2.6, 4.0})
            for (double v : {-70.0, 10.0, 85.0}) {
                const std::array<double, 4>& sig =
                    sigma_sets[static_cast<std::size_t>(point++ % 3)];
                const std::array<double, 3> sig3{sig[0], sig[2], sig[3]};
                const pixel_truth p = make_pixel(X, v, t);
                z_stats zv[kinds], zd[kinds];
                for (int n = 0; n < trials; ++n) {
                    const double h0 = p.h0 + sig[0] * unit(rng), h90 = p.h90 + sig[1] * unit(rng);
                    const double m0 = p.m0 + sig[2] * unit(rng), m90 = p.m90 + sig[3] * unit(rng);
                    const estimate_sigma sr = ratio_sigma(plan, h0, m0, m90, sig3, t.tau());
                    const estimate_sigma sl = ratio_sigma(plan, h0, m0, m90, sig3, t.tau(), true);
                    const estimate_sigma sq =
                        quadrature_sigma(plan, h0, h90, m0, m90, sig, t.tau());
                    const estimate e[kinds] = {ratio_estimate(h0, m0, m90, t, false),
                                               exact_ratio_estimate(h0, m0, m90, t),
                                               ratio_estimate(h0, m0, m90, t, true),
                                               quadrature_estimate(h0, h90, m0, m90, t),
                                               exact_quadrature_estimate(h0, h90, m0, m90, t)};
                    const estimate_sigma* s[kinds] = {&sr, &sr, &sl, &sq, &sq};
                    for (int k = 0; k < kinds; ++k) {
                        zv[k].add((e[k].v - p.v) / s[k]->velocity_mps);
                        zd[k].add(depth_error(e[k].depth, p.depth) / s[k]->depth_m);
                    }
                }
                const estimate_sigma at_truth = ratio_sigma(plan, p.h0, p.m0, p.m90, sig3, t.tau());
                const estimate_sigma q_truth =
                    quadrature_sigma(plan, p.h0, p.h90, p.m0, p.m90, sig, t.tau());
                std::ostringstream line;
                line << "tau=" << t.tau() * 1e3 << "ms X=" << X << " v=" << v << " sigma=("
                     << sig[0] << "," << sig[1] << "," << sig[2] << "," << sig[3]
                     << ") ratio sigma_v=" << at_truth.velocity_mps
                     << " sigma_d=" << at_truth.depth_m
                     << ", quadrature sigma_v=" << q_truth.velocity_mps
                     << " sigma_d=" << q_truth.depth_m << "\n   z std (v, d):";
                for (int k = 0; k < kinds; ++k) {
                    line << " " << names[k] << " " << zv[k].stddev() << " " << zd[k].stddev()
                         << ";";
                    INFO(line.str());
                    INFO(names[k] << ": z_v mean " << zv[k].mean() << " std " << zv[k].stddev()
                                  << ", z_d mean " << zd[k].mean() << " std " << zd[k].stddev());
                    CHECK(zv[k].stddev() > 0.95);
                    CHECK(zv[k].stddev() < 1.05);
                    CHECK(zd[k].stddev() > 0.95);
                    CHECK(zd[k].stddev() < 1.05);
                    if (k !=
                        linear) { // the linear formula is biased by |r| v: a spread is all it has
                        CHECK(std::fabs(zv[k].mean()) < 0.1);
                        CHECK(std::fabs(zd[k].mean()) < 0.1);
                    }
                    for (double z : {zv[k].stddev(), zd[k].stddev()}) {
                        lo[k] = std::min(lo[k], z);
                        hi[k] = std::max(hi[k], z);
                    }
                }
                MESSAGE(line.str());
            }
    for (int k = 0; k < kinds; ++k)
        MESSAGE(names[k] << ": z std over all points and both quantities in [" << lo[k] << ", "
                         << hi[k] << "]");
}

TEST_CASE("uncertainty: Monte Carlo z-scores of the model fit have unit spread") {
    // The 4-subframe quadrature plan captured one after another, 3 ms apart: a
    // single solution at every depth and speed (model.md), depth at t = 0.
    const std::vector<exposure_window> subs{
        {fh, 0, 0, T}, {fh, pi / 2, 3e-3, T}, {fg, 0, 6e-3, T}, {fg, pi / 2, 9e-3, T}};
    const pixel_model<sinusoid, sinusoid> pm(model, subs, 0.0);
    const pixel_fitter fitter(model, subs, 0.0, {.max_speed_mps = 150.0, .noise_sigma = sigma0});
    struct point {
        double depth, v;
        std::vector<double> sigma;
    };
    const std::vector<double> equal{sigma0, sigma0, sigma0, sigma0};
    const std::vector<double> mixed{sigma0, 0.5 * sigma0, sigma0, 0.5 * sigma0};
    const std::vector<point> points{
        {1.3, 15.0, equal}, {2.9, -60.0, equal}, {0.4, 80.0, mixed}, {4.1, 15.0, mixed}};
    std::mt19937_64 rng(99);
    std::normal_distribution<double> unit(0.0, 1.0);
    for (const point& pt : points) {
        const auto s = received_light::colocated(1.0, 0.0, pt.depth, pt.v, 0.0);
        std::vector<double> clean;
        for (const auto& w : subs)
            clean.push_back(model.difference(w, s));
        z_stats zv, zd, ev;
        int rejected = 0, ambiguous = 0;
        std::vector<double> y(subs.size());
        for (int n = 0; n < trials; ++n) {
            for (std::size_t j = 0; j < y.size(); ++j)
                y[j] = clean[j] + pt.sigma[j] * unit(rng);
            const fit_result f = fitter.fit(y);
            if (f.status != fit_status::ok) { // the fitter's 5-sigma chi^2 test: ~3e-4 of pixels
                ++rejected;
                ambiguous += f.status == fit_status::ambiguous;
                continue;
            }
            const estimate_sigma sg =
                fit_sigma(pm, {f.amplitude, f.phase_ref_rad, f.doppler_shift_rad_s}, pt.sigma);
            zv.add((f.velocity_mps - pt.v) / sg.velocity_mps);
            zd.add(depth_error(f.depth_m, pt.depth) / sg.depth_m);
            ev.add(f.velocity_mps - pt.v);
        }
        const pixel_parameters truth{1.0, phase_of_depth(plan, pt.depth), plan.doppler_shift(pt.v)};
        const estimate_sigma at_truth = fit_sigma(pm, truth, pt.sigma);
        const double crlb =
            cramer_rao_bound(pm, truth, std::span<const double>(pt.sigma)).velocity_mps;
        MESSAGE("fit d=" << pt.depth << " v=" << pt.v << " sigma=(" << pt.sigma[0] << ","
                         << pt.sigma[1] << "," << pt.sigma[2] << "," << pt.sigma[3] << "): sigma_v="
                         << at_truth.velocity_mps << " sigma_d=" << at_truth.depth_m
                         << " (CRLB sigma_v " << crlb << "), z std v " << zv.stddev() << " d "
                         << zd.stddev() << ", z mean v " << zv.mean() << " d " << zd.mean()
                         << ", MC velocity std / CRLB " << ev.stddev() / crlb << ", rejected "
                         << rejected << " (" << ambiguous << " ambiguous)");
        CHECK(rejected <= trials / 500);
        CHECK(ambiguous == 0);
        CHECK(zv.stddev() > 0.95);
        CHECK(zv.stddev() < 1.05);
        CHECK(zd.stddev() > 0.95);
        CHECK(zd.stddev() < 1.05);
        CHECK(std::fabs(zv.mean()) < 0.1);
        CHECK(std::fabs(zd.mean()) < 0.1);
        if (pt.sigma == equal) { // the unweighted fit is the ML fit: it attains the bound
            CHECK(at_truth.velocity_mps == doctest::Approx(crlb).epsilon(1e-6));
        } else { // it does not with unequal sigmas: the Fisher form would be too optimistic here
            CHECK(ev.stddev() / crlb > 1.1);
        }
    }
}

TEST_CASE("uncertainty: the 3-subframe ratio sigma equals the Cramer-Rao bound at the truth") {
    // Exactly determined: the closed forms invert the forward model (up to the
    // sum-frequency terms), so first-order propagation through them is J^-1 S J^-T = F^-1.
    const std::array<std::array<double, 3>, 3> sigma_sets{{{sigma0, sigma0, sigma0},
                                                           {sigma0, 0.5 * sigma0, 0.5 * sigma0},
                                                           {0.5 * sigma0, sigma0, 2 * sigma0}}};
    double worst = 0;
    int i = 0;
    for (const timing& t : timings)
        for (double X : {0.2, 1.1, 2.4, 5.0})
            for (double v : {-90.0, 0.5, 40.0}) {
                const auto& sig = sigma_sets[static_cast<std::size_t>(i++ % 3)];
                const pixel_truth p = make_pixel(X, v, t);
                const std::vector<exposure_window> subs{
                    {fh, 0, t.t0, T}, {fg, 0, t.t0, T}, {fg, pi / 2, t.t0, T}};
                const pixel_model<sinusoid, sinusoid> pm(model, subs, t.t_ref);
                const pixel_parameters truth{1.0, phase_of_depth(plan, p.depth),
                                             plan.doppler_shift(v)};
                const cramer_rao b = cramer_rao_bound(pm, truth, std::span<const double>(sig));
                const estimate_sigma s = ratio_sigma(plan, p.h0, p.m0, p.m90, sig, t.tau());
                INFO("X=" << X << " v=" << v << " tau=" << t.tau() << ": sigma_v " << s.velocity_mps
                          << " vs " << b.velocity_mps << ", sigma_d " << s.depth_m << " vs "
                          << b.depth_m);
                CHECK(close(s.velocity_mps, b.velocity_mps, 1e-4));
                CHECK(close(s.depth_m, b.depth_m, 1e-4));
                worst = std::max({worst, std::fabs(s.velocity_mps / b.velocity_mps - 1),
                                  std::fabs(s.depth_m / b.depth_m - 1)});
            }
    MESSAGE("ratio sigma vs CRLB: worst relative difference " << worst);
}

TEST_CASE("uncertainty: model.md's closed-form physical limit at v = 0") {
    // r = 0: sigma_r = sigma_h / |m|, sigma_v = sigma_r c (l - k) / (2 f_g T); the
    // phase at the best phase X = 0 reads sigma_m90 / |m|, and the drift adds tau D sigma_r.
    const double per_ratio = speed_of_light * static_cast<double>(plan.l - plan.k) / (2 * fg * T);
    const double c_over_2wg = speed_of_light / (2 * plan.illumination_rad_s());
    const double sh = 80, sm0 = 60, sm90 = 40;
    for (const timing& t : timings) {
        const pixel_truth p = make_pixel(0.0, 0.0, t);
        const estimate_sigma s = ratio_sigma(plan, p.h0, p.m0, p.m90, {sh, sm0, sm90}, t.tau());
        const double m = 1e5; // a T / 2 kappa, sinc(0) cos(0)
        CHECK(s.velocity_mps == doctest::Approx(sh / m * per_ratio).epsilon(1e-4));
        const double phi = std::hypot(sm90 / m, t.tau() * plan.beat_rad_s() * sh / m);
        CHECK(s.depth_m == doctest::Approx(c_over_2wg * phi).epsilon(1e-4));
    }
    // quadrature, equal sigmas: sigma_r = sigma / |M| at every phase (depth-independent precision)
    for (double X : {0.3, 1.5, 3.0, 4.7}) {
        const pixel_truth p = make_pixel(X, 0.0, timings[0]);
        const estimate_sigma s = quadrature_sigma(
            plan, p.h0, p.h90, p.m0, p.m90, {sigma0, sigma0, sigma0, sigma0}, timings[0].tau());
        CHECK(s.velocity_mps == doctest::Approx(sigma0 / 1e5 * per_ratio).epsilon(1e-4));
    }
}

TEST_CASE("uncertainty: undetermined pixels give +inf, bad noise levels throw") {
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const std::array<double, 3> s3{sigma0, sigma0, sigma0};
    const std::array<double, 4> s4{sigma0, sigma0, sigma0, sigma0};
    auto is_inf = [&](const estimate_sigma& s) {
        return s.velocity_mps == inf && s.depth_m == inf;
    };

    // zero signal
    CHECK(is_inf(ratio_sigma(plan, 0, 0, 0, s3, 1e-3)));
    CHECK(is_inf(ratio_sigma(plan, 0, 0, 0, s3, 0.0, true)));
    CHECK(is_inf(quadrature_sigma(plan, 0, 0, 0, 0, s4, 1e-3)));
    CHECK(is_inf(quadrature_sigma(plan, 5, -3, 0, 0, s4, 0.0)));
    // the plain ratio at a zero crossing of m0: velocity (and the drift-corrected depth)
    // undetermined
    CHECK(is_inf(ratio_sigma(plan, 10, 0, 1e5, s3, 1e-3)));
    // at or beyond the pole r = 1; the linear formula has none
    CHECK(is_inf(ratio_sigma(plan, 1e5, 1e5, 0, s3, 1e-3)));
    CHECK(is_inf(quadrature_sigma(plan, 2e5, 0, 1e5, 0, s4, 1e-3)));
    CHECK(std::isfinite(ratio_sigma(plan, 1e5, 1e5, 0, s3, 1e-3, true).velocity_mps));
    // non-finite measurements
    CHECK(is_inf(ratio_sigma(plan, nan, 1e5, 0, s3, 1e-3)));
    CHECK(is_inf(quadrature_sigma(plan, 1, 2, inf, 0, s4, 1e-3)));
    // noise-free inputs have zero sigma
    const estimate_sigma zero = ratio_sigma(plan, 100, 1e5, 2e4, {0, 0, 0}, 1e-3);
    CHECK(zero.velocity_mps == 0.0);
    CHECK(zero.depth_m == 0.0);
    // extreme magnitudes: never NaN
    for (double a : {1e-310, 1e-200, 1.0, 1e200, 1e300})
        for (double b : {0.0, 1e-310, 1.0, 1e300}) {
            const estimate_sigma r = ratio_sigma(plan, 0.3 * a, a, b, s3, 1e-3);
            const estimate_sigma q = quadrature_sigma(plan, 0.1 * a, 0.1 * b, a, b, s4, 1e-3);
            INFO("a=" << a << " b=" << b);
            CHECK(!std::isnan(r.velocity_mps));
            CHECK(!std::isnan(r.depth_m));
            CHECK(!std::isnan(q.velocity_mps));
            CHECK(!std::isnan(q.depth_m));
        }

    // fit: zero amplitude and non-finite estimates
    const std::vector<exposure_window> subs{
        {fh, 0, 0, T}, {fh, pi / 2, 0, T}, {fg, 0, 0, T}, {fg, pi / 2, 0, T}};
    const pixel_model<sinusoid, sinusoid> pm(model, subs, 0.0);
    const std::vector<double> fs(4, sigma0);
    CHECK(is_inf(fit_sigma(pm, {0.0, 1.0, 10.0}, fs)));
    CHECK(is_inf(fit_sigma(pm, {1.0, nan, 10.0}, fs)));
    CHECK(std::isfinite(fit_sigma(pm, {1.0, 1.0, 10.0}, fs).velocity_mps));

    // noise levels: negative, NaN or infinite throw, naming the input
    CHECK_THROWS_WITH_AS(ratio_sigma(plan, 1, 1e5, 0, {-1, sigma0, sigma0}, 0.0),
                         doctest::Contains("ratio_sigma: the noise std of h0"), domain_error);
    CHECK_THROWS_WITH_AS(ratio_sigma(plan, 1, 1e5, 0, {sigma0, nan, sigma0}, 0.0),
                         doctest::Contains("noise std of m0"), domain_error);
    CHECK_THROWS_WITH_AS(ratio_sigma(plan, 1, 1e5, 0, {sigma0, sigma0, inf}, 0.0),
                         doctest::Contains("noise std of m90"), domain_error);
    CHECK_THROWS_WITH_AS(ratio_sigma(plan, 1, 1e5, 0, s3, nan), doctest::Contains("t_mid - t_ref"),
                         domain_error);
    CHECK_THROWS_WITH_AS(quadrature_sigma(plan, 1, 1, 1e5, 0, {sigma0, -2, sigma0, sigma0}, 0.0),
                         doctest::Contains("quadrature_sigma: the noise std of h90"), domain_error);
    CHECK_THROWS_WITH_AS(quadrature_sigma(plan, 1, 1, 1e5, 0, {sigma0, sigma0, sigma0, nan}, 0.0),
                         doctest::Contains("noise std of m90"), domain_error);
    // the validation runs before the zero-signal shortcut
    CHECK_THROWS_AS(ratio_sigma(plan, 0, 0, 0, {sigma0, -1, sigma0}, 0.0), domain_error);
    std::vector<double> bad = fs;
    bad[2] = -1;
    CHECK_THROWS_WITH_AS(fit_sigma(pm, {1.0, 1.0, 10.0}, bad),
                         doctest::Contains("noise std of subframe 2"), domain_error);
    bad[2] = nan;
    CHECK_THROWS_WITH_AS(fit_sigma(pm, {0.0, 1.0, 10.0}, bad), doctest::Contains("subframe 2"),
                         domain_error);
    CHECK_THROWS_WITH_AS(fit_sigma(pm, {1.0, 1.0, 10.0}, std::vector<double>(3, sigma0)),
                         doctest::Contains("3 noise levels for 4 subframes"), domain_error);
}
