// pool_measurements and pooled_denoise on synthetic measurements built from
// the model: exact on noise-free data, at the bound of N pooled pixels with
// honest sigmas under Gaussian noise, unusable pixels left out and NaN, depth
// steps kept, and the same bits for 1, 2 and 5 threads.
#include <doctest/doctest.h>

#include <cmath>
#include <complex>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include <dtof/denoise/pooled.hpp>
#include <dtof/estimate/phase.hpp>
#include <dtof/estimate/quadrature.hpp>

using namespace dtof;

namespace {

const frequency_plan plan = make_plan(30e6, 1.5e-3);
constexpr double mid = 0.75e-3; // homodyne midpoint after the reference time

/// Measurements of a w x h field: pixel (x, y) at velocity v(x, y), midpoint
/// phase phi(x, y) and homodyne magnitude a(x, y) [electrons], with Gaussian
/// noise of variance `var` on every measurement (0: none, the variances then 1).
struct field {
    int w, h;
    std::vector<float> h0, h90, m0, m90, var;
    std::vector<std::uint8_t> usable;
    std::vector<double> v, depth; ///< truth: velocity, and depth at the reference time

    template <class V, class P, class A>
    field(int w_, int h_, V&& velocity, P&& phase, A&& mag, double variance, std::uint64_t seed)
        : w(w_), h(h_) {
        const std::size_t n = static_cast<std::size_t>(w * h);
        h0.resize(n), h90.resize(n), m0.resize(n), m90.resize(n);
        var.assign(n, static_cast<float>(variance > 0 ? variance : 1.0));
        usable.assign(n, 1);
        v.resize(n), depth.resize(n);
        std::mt19937_64 rng(seed);
        std::normal_distribution<double> g(0.0, variance > 0 ? std::sqrt(variance) : 1.0);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const std::size_t i = static_cast<std::size_t>(y * w + x);
                const double vel = velocity(x, y), phi = phase(x, y), a = mag(x, y);
                const double dw = plan.doppler_shift(vel);
                // the exact quadrature model: H = r(y, phi) M
                const double r = quadrature_ratio_model(plan, 0.5 * dw * plan.exposure_s(), phi);
                const std::complex<double> M = std::polar(a, phi), H = r * M;
                auto noisy = [&](double value) {
                    return static_cast<float>(variance > 0 ? value + g(rng) : value);
                };
                m0[i] = noisy(M.real()), m90[i] = noisy(-M.imag());
                h0[i] = noisy(H.real()), h90[i] = noisy(-H.imag());
                v[i] = vel;
                depth[i] = corrected_depth(plan, wrap_phase(phi), dw, mid, 0.0);
            }
    }
    pooled_measurements view() const {
        auto f = [&](const std::vector<float>& p) {
            return image_view<const float>(p.data(), w, h);
        };
        return {f(h0),  f(h90), f(m0),
                f(m90), f(var), f(var),
                f(var), f(var), image_view<const std::uint8_t>(usable.data(), w, h)};
    }
};

auto constant(double c) {
    return [c](int, int) { return c; };
}

bool same_bits(const image_buffer<float>& a, const image_buffer<float>& b) {
    return a.pixels.size() == b.pixels.size() &&
           std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

} // namespace

TEST_CASE("noise-free measurements: the pooled estimate is the truth") {
    for (double v : {-60.0, -3.0, 0.0, 7.0, 90.0}) {
        CAPTURE(v);
        // a phase ramp and an amplitude texture: every pixel has its own M
        const field f(
            24, 16, constant(v), [](int x, int y) { return 1.0 + 0.01 * x + 0.005 * y; },
            [](int x, int y) { return 1e4 * (1.0 + 0.5 * std::sin(0.7 * x + 0.3 * y)); }, 0.0, 1);
        const pooled_maps p = pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid);
        for (int y = 2; y < f.h - 2; ++y)
            for (int x = 2; x < f.w - 2; ++x) {
                const std::size_t i = static_cast<std::size_t>(y * f.w + x);
                CHECK(p.velocity.pixels[i] == doctest::Approx(v).epsilon(1e-5).scale(1e-4));
            }
        // one pixel, no pooling: the per-pixel estimator's depth
        const std::size_t c = static_cast<std::size_t>(8 * f.w + 12);
        const pooled_maps one = pool_measurements(plan, pooled_estimator::quadrature, f.view(), mid,
                                                  0, [](int, int, int, int) { return 1.0; });
        CHECK(one.depth.pixels[c] == doctest::Approx(f.depth[c]).epsilon(1e-5));
        CHECK(one.velocity.pixels[c] == doctest::Approx(v).epsilon(1e-5).scale(1e-4));
    }
}

TEST_CASE("the ratio estimator pools h m over m^2 and inverts it exactly") {
    // psi = 0 only: h = r m with the ratio of velocity_of_ratio (difference terms, which the
    // inversion's sum-frequency correction changes by ~1e-5 relative)
    const double v = 12.0;
    const double r = plan.ratio_of_velocity(v);
    const int w = 15, h = 15;
    std::vector<float> h0, m0, m90, var(static_cast<std::size_t>(w * h), 1.0f);
    for (int i = 0; i < w * h; ++i) {
        const double a = 5e3 + 10.0 * i;
        m0.push_back(static_cast<float>(a)), m90.push_back(static_cast<float>(0.3 * a));
        h0.push_back(static_cast<float>(r * a));
    }
    std::vector<std::uint8_t> usable(var.size(), 1);
    auto f = [&](const std::vector<float>& p) { return image_view<const float>(p.data(), w, h); };
    const pooled_measurements m{
        f(h0),  {},     f(m0),
        f(m90), f(var), {},
        f(var), f(var), image_view<const std::uint8_t>(usable.data(), w, h)};
    const pooled_maps p = pooled_denoise(plan, pooled_estimator::ratio, m, mid);
    CHECK(p.velocity(7, 7) == doctest::Approx(velocity_of_ratio(plan, r)).epsilon(1e-6));
    CHECK(p.velocity(7, 7) == doctest::Approx(v).epsilon(1e-4));
}

TEST_CASE("Gaussian noise: RMSE at the bound of the pooled pixels, sigmas honest") {
    // a uniform field, every pixel alike: the 9 x 9 pool of an interior pixel has
    // var(r) = sigma^2 / (81 |M|^2) (H's two components, |M|^2 = sum of both squared),
    // dv/dr = D / (1 - r)^2 / doppler_shift_per_mps; phase var = sigma^2 / (2 * 81 |M|^2)
    const double a = 2e4, sigma = 150.0, v = 4.0;
    const field f(64, 64, constant(v), constant(2.0), constant(a), sigma * sigma, 3);
    const pooled_maps p = pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid);
    const double r = plan.ratio_of_velocity(v);
    const double bound_v =
        sigma / (9.0 * a) * plan.beat_rad_s() / ((1 - r) * (1 - r)) / plan.doppler_shift_per_mps();
    double se = 0, sz = 0, sd = 0, szd = 0;
    int n = 0;
    for (int y = 4; y < f.h - 4; ++y)
        for (int x = 4; x < f.w - 4; ++x) {
            const std::size_t i = static_cast<std::size_t>(y * f.w + x);
            const double e = p.velocity.pixels[i] - f.v[i], ed = p.depth.pixels[i] - f.depth[i];
            se += e * e;
            sz += e * e / (p.velocity_sigma.pixels[i] * p.velocity_sigma.pixels[i]);
            sd += ed * ed;
            szd += ed * ed / (p.depth_sigma.pixels[i] * p.depth_sigma.pixels[i]);
            ++n;
        }
    const double rmse = std::sqrt(se / n);
    MESSAGE("pooled RMSE " << rmse << " m/s, bound " << bound_v << "; depth RMSE "
                           << std::sqrt(sd / n) * 1e3 << " mm; z rms velocity " << std::sqrt(sz / n)
                           << ", depth " << std::sqrt(szd / n));
    // neighbouring pools share pixels: ~3136 values, ~40 independent pools' worth
    CHECK(rmse / bound_v == doctest::Approx(1.0).epsilon(0.25));
    CHECK(std::sqrt(sz / n) == doctest::Approx(1.0).epsilon(0.25));
    CHECK(std::sqrt(szd / n) == doctest::Approx(1.0).epsilon(0.25));
    CHECK(p.pixels(32, 32) > 70.0f); // a uniform field: nearly all 81 pooled
}

TEST_CASE("unusable pixels are not pooled and stay NaN; depth steps are kept") {
    const auto step = [](int x, int) { return x < 10 ? 1.0 : 2.5; }; // phase: 0.6 m apart
    const auto vel = [](int x, int) { return x < 10 ? 0.0 : 30.0; };
    field f(20, 12, vel, step, constant(3e4), 100.0 * 100.0, 5);
    const pooled_maps before = pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid);
    // the right side's pooled velocity does not see the left side's 0 m/s
    double left = 0, right = 0;
    for (int y = 0; y < f.h; ++y) {
        left += before.velocity(9, y);
        right += before.velocity(10, y);
    }
    CHECK(left / f.h == doctest::Approx(0.0).scale(1.0).epsilon(3.0));
    CHECK(right / f.h == doctest::Approx(30.0).epsilon(0.1));
    // an unusable pixel with wild values changes nothing and comes out NaN
    const std::size_t k = static_cast<std::size_t>(5 * f.w + 4);
    f.usable[k] = 0;
    const pooled_maps kept = pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid);
    f.h0[k] = 1e9f, f.m0[k] = std::numeric_limits<float>::quiet_NaN();
    const pooled_maps after = pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid);
    CHECK(std::isnan(after.velocity.pixels[k]));
    CHECK(std::isnan(after.depth_sigma.pixels[k]));
    CHECK(same_bits(kept.velocity, after.velocity));
    CHECK(same_bits(kept.velocity_sigma, after.velocity_sigma));
    // pixels to estimate: only those; the others still pooled
    std::vector<std::uint8_t> only(f.usable.size(), 0);
    only[static_cast<std::size_t>(6 * f.w + 6)] = 1;
    pooled_measurements m = f.view();
    m.estimate = image_view<const std::uint8_t>(only.data(), f.w, f.h);
    const pooled_maps one = pooled_denoise(plan, pooled_estimator::quadrature, m, mid);
    CHECK(one.velocity(6, 6) == after.velocity(6, 6));
    CHECK(std::isnan(one.velocity(7, 6)));
}

TEST_CASE("pooled denoising: the same bits on 1, 2 and 5 threads") {
    const field f(
        53, 37, [](int x, int y) { return 0.3 * x - 0.2 * y; },
        [](int x, int y) { return (x + y) % 17 < 8 ? 1.0 : 1.5; },
        [](int x, int) { return 8e3 + 300.0 * x; }, 90.0 * 90.0, 9);
    const pooled_maps one =
        pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid, {}, 1);
    for (int t : {2, 5}) {
        CAPTURE(t);
        const pooled_maps p =
            pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid, {}, t);
        CHECK(same_bits(one.velocity, p.velocity));
        CHECK(same_bits(one.depth, p.depth));
        CHECK(same_bits(one.velocity_sigma, p.velocity_sigma));
        CHECK(same_bits(one.depth_sigma, p.depth_sigma));
    }
}

TEST_CASE("pooled denoising refuses bad arguments") {
    const field f(8, 8, constant(1.0), constant(1.0), constant(1e4), 0.0, 1);
    pooled_options o;
    o.depth_strength = 0;
    CHECK_THROWS_AS(pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid, o),
                    domain_error);
    o = {};
    o.search_radius = -1;
    CHECK_THROWS_AS(pooled_denoise(plan, pooled_estimator::quadrature, f.view(), mid, o),
                    domain_error);
    pooled_measurements m = f.view();
    m.h90 = {};
    CHECK_THROWS_AS(pooled_denoise(plan, pooled_estimator::quadrature, m, mid), domain_error);
}

TEST_CASE("pooled_denoise is pool_measurements with its similarity, in single precision") {
    // a textured, moving, two-depth field at low light: every sum and term of the moments
    const field f(
        41, 29, [](int x, int y) { return 0.5 * x - 0.3 * y; },
        [](int x, int y) { return (x * x + y * y) < 300 ? 0.7 : 2.9; },
        [](int x, int y) { return 3e3 + 2e3 * std::sin(0.4 * x) + 30.0 * y; }, 60.0 * 60.0, 13);
    for (pooled_estimator kind : {pooled_estimator::quadrature, pooled_estimator::ratio}) {
        CAPTURE(int(kind));
        const pooled_options o;
        const pooled_maps fast = pooled_denoise(plan, kind, f.view(), mid, o, 2);
        const pooled_maps slow = pool_measurements(plan, kind, f.view(), mid, o.search_radius,
                                                   phasor_similarity(f.view(), o), 2);
        double dv = 0, dd = 0, ds = 0, dz = 0, dn = 0;
        for (std::size_t i = 0; i < fast.velocity.pixels.size(); ++i) {
            REQUIRE(std::isfinite(fast.velocity.pixels[i]) ==
                    std::isfinite(slow.velocity.pixels[i]));
            const double sv = slow.velocity_sigma.pixels[i], sd = slow.depth_sigma.pixels[i];
            dv = std::max(dv, std::fabs(fast.velocity.pixels[i] - slow.velocity.pixels[i]) / sv);
            dd = std::max(dd, std::fabs(fast.depth.pixels[i] - slow.depth.pixels[i]) / sd);
            ds = std::max(ds, std::fabs(fast.velocity_sigma.pixels[i] / sv - 1.0));
            dz = std::max(dz, std::fabs(fast.depth_sigma.pixels[i] / sd - 1.0));
            dn = std::max(dn, double(std::fabs(fast.pixels.pixels[i] - slow.pixels.pixels[i])));
        }
        MESSAGE("largest differences: velocity " << dv << " sigma, depth " << dd
                                                 << " sigma; sigmas " << ds << ", " << dz
                                                 << " relative; pool size " << dn);
        CHECK(dv < 1e-3);
        CHECK(dd < 1e-3);
        CHECK(ds < 1e-3);
        CHECK(dz < 1e-3);
        CHECK(dn < 1e-3);
    }
}
