// The flow and the warp against fields known in closed form: a smooth
// synthetic texture f sampled at p + u(p) is the reference image of the
// moving image f, so u is the exact flow at every reference pixel. End-point
// errors (EPE) are printed and bounded.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "dtof/align/align.hpp"
#include "dtof/sim/random.hpp"

using namespace dtof;

namespace {

constexpr int W = 160, H = 120;
constexpr double two_pi_ = 6.283185307179586;

/// A band-limited texture: a sum of plane waves of 7 to 40 pixel wavelength
/// around a level of 150 (like sqrt(A + B) of some 2e4 electrons).
struct texture {
    struct wave {
        double kx, ky, phase, amplitude;
    };
    std::vector<wave> waves;
    explicit texture(std::uint64_t seed) {
        sim::random_source rng(seed);
        for (int i = 0; i < 16; ++i) {
            const double angle = two_pi_ * rng.uniform();
            const double wavelength = 7.0 + 33.0 * rng.uniform();
            const double k = two_pi_ / wavelength;
            waves.push_back({k * std::cos(angle), k * std::sin(angle), two_pi_ * rng.uniform(),
                             4.0 + 6.0 * rng.uniform()});
        }
    }
    double operator()(double x, double y) const {
        double v = 150.0;
        for (const auto& w : waves)
            v += w.amplitude * std::sin(w.kx * x + w.ky * y + w.phase);
        return v;
    }
};

using field = std::function<std::array<double, 2>(double, double)>;

struct pair_of_images {
    image_buffer<float> reference, moving;
};

/// reference(p) = f(p + u(p)), moving(q) = f(q), plus Gaussian noise of `sigma`.
pair_of_images make_pair(const texture& f, const field& u, double sigma, std::uint64_t seed) {
    pair_of_images p{image_buffer<float>(W, H), image_buffer<float>(W, H)};
    sim::random_source rng(seed);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const auto d = u(x, y);
            p.reference(x, y) = static_cast<float>(f(x + d[0], y + d[1]) + sigma * rng.normal());
            p.moving(x, y) = static_cast<float>(f(x, y) + sigma * rng.normal());
        }
    return p;
}

struct epe {
    double mean = 0.0, p95 = 0.0, max = 0.0;
};

/// End-point error over the pixels at least `margin` pixels inside the frame
/// whose true source is inside the frame too.
epe end_point_error(const flow_field& flow, const field& u, int margin) {
    std::vector<double> e;
    for (int y = margin; y < H - margin; ++y)
        for (int x = margin; x < W - margin; ++x) {
            const auto d = u(x, y);
            if (x + d[0] < margin || y + d[1] < margin || x + d[0] > W - 1 - margin ||
                y + d[1] > H - 1 - margin)
                continue;
            e.push_back(std::hypot(flow.dx(x, y) - d[0], flow.dy(x, y) - d[1]));
        }
    REQUIRE(e.size() > 1000);
    epe r;
    for (double v : e)
        r.mean += v;
    r.mean /= static_cast<double>(e.size());
    std::sort(e.begin(), e.end());
    r.p95 = e[static_cast<std::size_t>(0.95 * static_cast<double>(e.size()))];
    r.max = e.back();
    return r;
}

epe measure(const char* what, const field& u, double sigma) {
    const texture f(7);
    const auto p = make_pair(f, u, sigma, 11);
    const flow_field flow = estimate_flow(p.reference.view(), p.moving.view());
    REQUIRE(flow.width() == W);
    REQUIRE(flow.height() == H);
    const epe e = end_point_error(flow, u, 6);
    std::printf("flow %-44s EPE mean %.4f  p95 %.4f  max %.3f px\n", what, e.mean, e.p95, e.max);
    return e;
}

} // namespace

TEST_CASE("flow: a sub-pixel translation") {
    const field u = [](double, double) { return std::array<double, 2>{1.37, -0.62}; };
    const epe e = measure("translation (1.37, -0.62) px", u, 0.0);
    CHECK(e.mean < 0.02);
    CHECK(e.p95 < 0.05);
    const epe noisy = measure("translation (1.37, -0.62) px, noise 0.5", u, 0.5);
    CHECK(noisy.mean < 0.1);
    CHECK(noisy.p95 < 0.25);
}

TEST_CASE("flow: a large translation needs the pyramid") {
    const field u = [](double, double) { return std::array<double, 2>{-6.4, 4.3}; };
    const epe e = measure("translation (-6.4, 4.3) px", u, 0.0);
    CHECK(e.mean < 0.03);
    CHECK(e.p95 < 0.08);
    // without the pyramid, a window of sigma 2 cannot see 7.7 px
    const texture f(7);
    const auto p = make_pair(f, u, 0.0, 11);
    flow_options single;
    single.levels = 1;
    const epe flat =
        end_point_error(estimate_flow(p.reference.view(), p.moving.view(), single), u, 6);
    std::printf("flow %-44s EPE mean %.4f\n", "the same on one level only", flat.mean);
    CHECK(flat.mean > 1.0);
}

TEST_CASE("flow: a smooth field (rotation, scale and a wave)") {
    const field u = [](double x, double y) {
        const double cx = 79.5, cy = 59.5, a = 0.02, s = 0.01;
        return std::array<double, 2>{
            s * (x - cx) - a * (y - cy) + 1.2 * std::sin(two_pi_ * y / 120.0),
            a * (x - cx) + s * (y - cy) + 0.8 * std::cos(two_pi_ * x / 160.0)};
    };
    const epe e = measure("smooth field (up to 3.3 px)", u, 0.0);
    CHECK(e.mean < 0.05);
    CHECK(e.p95 < 0.12);
    const epe noisy = measure("smooth field, noise 0.5", u, 0.5);
    CHECK(noisy.mean < 0.12);
}

TEST_CASE("flow: pixels without data take no part") {
    const field u = [](double, double) { return std::array<double, 2>{0.8, 0.5}; };
    const texture f(3);
    auto p = make_pair(f, u, 0.0, 5);
    // a band of NaN in both images (an invalid region of a layout)
    for (int y = 50; y < 60; ++y)
        for (int x = 0; x < W; ++x) {
            p.reference(x, y) = std::numeric_limits<float>::quiet_NaN();
            p.moving(x, y) = std::numeric_limits<float>::quiet_NaN();
        }
    const flow_field flow = estimate_flow(p.reference.view(), p.moving.view());
    double worst = 0.0, sum = 0.0;
    int count = 0;
    bool finite = true;
    for (int y = 6; y < H - 6; ++y)
        for (int x = 6; x < W - 6; ++x) {
            finite = finite && std::isfinite(flow.dx(x, y)) && std::isfinite(flow.dy(x, y));
            if (y >= 44 && y < 66) continue; // the band and the window around it
            const double e = std::hypot(flow.dx(x, y) - 0.8, flow.dy(x, y) - 0.5);
            worst = std::fmax(worst, e);
            sum += e;
            ++count;
        }
    CHECK(finite);
    std::printf("flow %-44s EPE mean %.4f  max %.3f px\n", "(0.8, 0.5) px beside a band of no data",
                sum / count, worst);
    CHECK(sum / count < 0.03);
    CHECK(worst < 0.25);
}

TEST_CASE("bilinear sampling: exact on a bilinear function, NaN without a source") {
    image_buffer<float> img(5, 4);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x)
            img(x, y) = static_cast<float>(2.0 + 3.0 * x - 1.5 * y + 0.25 * x * y);
    auto g = [](double x, double y) { return 2.0 + 3.0 * x - 1.5 * y + 0.25 * x * y; };
    CHECK(sample_bilinear(img.view(), 1.25, 2.5) == doctest::Approx(g(1.25, 2.5)));
    CHECK(sample_bilinear(img.view(), 4.0, 3.0) == doctest::Approx(g(4.0, 3.0)));
    CHECK(sample_bilinear(img.view(), 3.5, 3.0) == doctest::Approx(g(3.5, 3.0)));
    // the border pixels' footprints reach half a pixel beyond their centres
    CHECK(sample_bilinear(img.view(), -0.4, 1.0) == doctest::Approx(g(0.0, 1.0)));
    CHECK(sample_bilinear(img.view(), 4.5, 3.5) == doctest::Approx(g(4.0, 3.0)));
    CHECK(std::isnan(sample_bilinear(img.view(), -0.51, 1.0)));
    CHECK(std::isnan(sample_bilinear(img.view(), 1.0, 3.501)));
    CHECK(std::isnan(sample_bilinear(img.view(), std::nan(""), 1.0)));
    img(2, 1) = std::numeric_limits<float>::quiet_NaN();
    CHECK(std::isnan(sample_bilinear(img.view(), 1.5, 1.5)));
    // the NaN pixel has zero weight here
    CHECK(sample_bilinear(img.view(), 1.0, 1.5) == doctest::Approx(g(1.0, 1.5)));
}

TEST_CASE("warp: the true flow maps the moving image onto the reference") {
    const field u = [](double x, double) { return std::array<double, 2>{2.5 + 0.01 * x, -1.25}; };
    const texture f(9);
    const auto p = make_pair(f, u, 0.0, 1);
    flow_field truth(W, H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            truth.dx(x, y) = static_cast<float>(u(x, y)[0]);
            truth.dy(x, y) = static_cast<float>(u(x, y)[1]);
        }
    const auto warped = warp_bilinear(p.moving.view(), truth);
    double worst = 0.0;
    std::size_t no_source = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double sx = x + u(x, y)[0], sy = y + u(x, y)[1];
            const bool inside = sx >= -0.5 && sy >= -0.5 && sx <= W - 0.5 && sy <= H - 0.5;
            CHECK(std::isfinite(warped(x, y)) == inside);
            if (!inside) {
                ++no_source;
                continue;
            }
            if (sx < 0 || sy < 0 || sx > W - 1 || sy > H - 1) continue; // held at the border
            worst = std::fmax(worst, std::fabs(warped(x, y) - p.reference(x, y)));
        }
    // bilinear interpolation of waves of >= 7 px wavelength: a few % of their amplitude
    CHECK(worst < 4.0);
    CHECK(no_source > 0);
    // a keep mask drops pixels
    image_buffer<std::uint8_t> keep(W, H, 1);
    keep(10, 10) = 0;
    CHECK(std::isnan(warp_bilinear(p.moving.view(), truth, keep.view())(10, 10)));
    CHECK_THROWS_AS(warp_bilinear(p.moving.view(), flow_field(W - 1, H)), domain_error);
}

TEST_CASE("occlusion: a square moving over a still background") {
    // background: texture f at rest; a 40 x 40 square of another texture g
    // at x0 in the reference and at x0 + 4 in the moving image
    const texture f(21), g(22);
    const int x0 = 50, y0 = 40, side = 40, shift = 4;
    image_buffer<float> ref(W, H), mov(W, H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const bool in_ref = x >= x0 && x < x0 + side && y >= y0 && y < y0 + side;
            const bool in_mov =
                x >= x0 + shift && x < x0 + shift + side && y >= y0 && y < y0 + side;
            ref(x, y) = static_cast<float>(in_ref ? g(x - x0, y) + 60.0 : f(x, y));
            mov(x, y) = static_cast<float>(in_mov ? g(x - x0 - shift, y) + 60.0 : f(x, y));
        }
    // the flow works on sqrt(A + B): hand it squares
    for (auto* img : {&ref, &mov})
        for (auto& v : img->pixels)
            v = v * v;
    const auto a = align_subframe(ref.view(), mov.view());
    // the background the square uncovers in the moving image is hidden in the reference,
    // and the background the square covers in the moving image has no source there
    std::size_t covered = 0, dropped_covered = 0, inner = 0, inner_good = 0;
    for (int y = y0 + 4; y < y0 + side - 4; ++y)
        for (int x = 0; x < W; ++x) {
            if (x >= x0 + side && x < x0 + side + shift) {
                ++covered;
                dropped_covered += a.keep(x, y) == 0;
            }
            if (x >= x0 + 6 && x < x0 + side - 6) {
                ++inner;
                inner_good += a.keep(x, y) && std::fabs(a.flow.dx(x, y) - shift) < 0.1 &&
                              std::fabs(a.flow.dy(x, y)) < 0.1;
            }
        }
    std::printf("occlusion: %zu of %zu covered pixels dropped, %zu of %zu square pixels "
                "within 0.1 px\n",
                dropped_covered, covered, inner_good, inner);
    // the window straddles the boundary: some covered pixels take the square's
    // motion in both directions and pass the check
    CHECK(dropped_covered >= covered * 3 / 5);
    CHECK(inner_good >= inner * 9 / 10);
    CHECK(a.dropped < static_cast<std::size_t>(W * H / 20));
}

TEST_CASE("alignment gives the same bits for 1, 2 and 5 threads") {
    // a smooth field with a hole without data: every path of the flow
    const field u = [](double x, double y) {
        return std::array<double, 2>{1.5 + 0.02 * (y - 60), -0.8 + 0.015 * (x - 80)};
    };
    auto p = make_pair(texture(31), u, 0.5, 5);
    for (int y = 70; y < 80; ++y)
        for (int x = 20; x < 35; ++x)
            p.moving(x, y) = std::numeric_limits<float>::quiet_NaN();
    for (auto* img : {&p.reference, &p.moving})
        for (auto& v : img->pixels)
            v = v * v; // align_subframe takes A + B
    auto same = [](const image_buffer<float>& a, const image_buffer<float>& b) {
        return std::equal(a.pixels.begin(), a.pixels.end(), b.pixels.begin(), b.pixels.end(),
                          [](float x, float y) { return std::memcmp(&x, &y, sizeof x) == 0; });
    };
    const auto one = align_subframe(p.reference.view(), p.moving.view(), {}, 1);
    for (int threads : {2, 5, 0}) {
        CAPTURE(threads);
        const auto many = align_subframe(p.reference.view(), p.moving.view(), {}, threads);
        CHECK(same(one.flow.dx, many.flow.dx));
        CHECK(same(one.flow.dy, many.flow.dy));
        CHECK(one.keep.pixels == many.keep.pixels);
        CHECK(one.dropped == many.dropped);
    }
    // and the flow is right (noise 0.5 and a hole: 0.06 px measured)
    const epe e = end_point_error(one.flow, u, 6);
    std::printf("flow smooth field, noise 0.5, a hole, any threads EPE mean %.4f\n", e.mean);
    CHECK(e.mean < 0.09);
}

TEST_CASE("pyramid: a fully valid image stays valid at every level, corners included") {
    // 9 x 7 -> 5 x 4 -> 3 x 2 -> 2 x 1 -> 1 x 1, a ramp: each coarse pixel is a
    // normalised binomial average, so it lies within the ramp's range.
    dtof::image_buffer<float> img(9, 7);
    for (int y = 0; y < 7; ++y)
        for (int x = 0; x < 9; ++x)
            img(x, y) = static_cast<float>(x + 10 * y);
    auto level = dtof::downsample_half(std::as_const(img).view());
    for (int expected_w : {5, 3, 2, 1}) {
        INFO("level of width " << level.width);
        CHECK(level.width == expected_w);
        for (int y = 0; y < level.height; ++y)
            for (int x = 0; x < level.width; ++x) {
                CHECK(std::isfinite(level(x, y)));
                CHECK(level(x, y) >= 0.0f);
                CHECK(level(x, y) <= 68.0f);
            }
        if (level.width > 1) level = dtof::downsample_half(std::as_const(level).view());
    }
    // one column of data next to a missing one: still data there, none where all is missing
    dtof::image_buffer<float> half(4, 4, std::numeric_limits<float>::quiet_NaN());
    for (int y = 0; y < 4; ++y)
        half(0, y) = half(1, y) = 1.0f;
    const auto coarse = dtof::downsample_half(std::as_const(half).view());
    CHECK(coarse(0, 0) == doctest::Approx(1.0));
    CHECK(std::isnan(coarse(1, 0)));
}

TEST_CASE("bad input is refused with a message") {
    image_buffer<float> a(20, 20, 1.0f), b(21, 20, 1.0f), tiny(2, 2, 1.0f);
    CHECK_THROWS_AS(estimate_flow(a.view(), b.view()), domain_error);
    CHECK_THROWS_AS(estimate_flow(tiny.view(), tiny.view()), domain_error);
    flow_options o;
    o.iterations = 0;
    CHECK_THROWS_AS(estimate_flow(a.view(), a.view(), o), domain_error);
    o = {};
    o.regularization = 0.0;
    CHECK_THROWS_AS(estimate_flow(a.view(), a.view(), o), domain_error);
    CHECK_THROWS_AS(consistent_flow_mask(flow_field(3, 3), flow_field(4, 3), 1.0), domain_error);
    capture_meta empty;
    CHECK_THROWS_AS(reference_subframe(empty), domain_error);
}
