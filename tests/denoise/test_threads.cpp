// The non-local means pass against a direct evaluation of its formula
// (nlm.hpp's file comment), pixel by pixel in double precision, and the
// denoiser's results for 1, 2 and 5 threads, which must be the same bits.
// The maps are taller than one band of rows, and one search window reaches
// over more than one band, so the bands' sums meet at many rows.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include <dtof/denoise/denoise.hpp>

#include "scene.hpp"

using namespace dtof;

namespace {

/// A w x h map: the scene's velocity tiled, noise of std 2 / amplitude, some
/// pixels unusable; the guide is the data, its variance from the weights.
detail::nlm_plane make_plane(int w, int h, std::uint64_t seed) {
    scene::gaussian g(seed);
    detail::nlm_plane p{image_buffer<float>(w, h), image_buffer<float>(w, h),
                        image_buffer<float>(w, h, 0.0f)};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int sx = x % scene::width, sy = y % scene::height;
            const double a = scene::amplitude(sx, sy);
            p.value(x, y) = static_cast<float>(scene::velocity(sx, sy) + 2.0 / a * g());
            p.weight(x, y) = g() > 2.2 ? 0.0f : static_cast<float>(a * a);
            p.variance(x, y) = p.weight(x, y) > 0 ? 4.0f / p.weight(x, y) : 0.0f;
        }
    return p;
}

detail::nlm_plane make_depth(int w, int h) {
    detail::nlm_plane d;
    d.value = image_buffer<float>(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            d.value(x, y) = static_cast<float>(scene::depth(x % scene::width, y % scene::height));
    d.value(3, 5) = NAN;
    return d;
}

/// out_p = sum_q s w_q x_q / sum_q s w_q over the search window, s as in nlm.hpp,
/// and its variance sigma^2 sum_q s^2 w_q / (sum_q s w_q)^2.
std::pair<double, double> reference_value(const detail::nlm_plane& data,
                                          const detail::nlm_plane* depth,
                                          const detail::nlm_pass_settings& s, int px, int py) {
    const int w = data.width(), h = data.height(), R = s.search_radius, P = s.patch_radius;
    auto usable = [&](int x, int y) {
        return x >= 0 && y >= 0 && x < w && y < h && data.weight(x, y) > 0;
    };
    double num = 0, den = 0, sq = 0;
    for (int qy = py - R; qy <= py + R; ++qy)
        for (int qx = px - R; qx <= px + R; ++qx) {
            if (!usable(qx, qy)) continue;
            double sum = 0;
            int n = 0;
            for (int j = -P; j <= P; ++j)
                for (int i = -P; i <= P; ++i) {
                    if (!usable(px + i, py + j) || !usable(qx + i, qy + j)) continue;
                    const double d = data.value(px + i, py + j) - data.value(qx + i, qy + j);
                    sum += d * d / (data.variance(px + i, py + j) + data.variance(qx + i, qy + j));
                    ++n;
                }
            double e = 2.0 * std::fmax(sum / n - 1.0, 0.0) / (s.strength * s.strength);
            if (depth) {
                const double zp = depth->value(px, py), zq = depth->value(qx, qy);
                if (std::isfinite(zp) && std::isfinite(zq))
                    e += (zp - zq) * (zp - zq) / (2.0 * s.depth_scale * s.depth_scale);
            }
            const double sim = std::exp(-e);
            num += sim * data.weight(qx, qy) * data.value(qx, qy);
            den += sim * data.weight(qx, qy);
            sq += sim * sim * data.weight(qx, qy);
        }
    return {num / den, s.sigma2 * sq / (den * den)};
}

bool same_bits(const image_buffer<float>& a, const image_buffer<float>& b) {
    return a.same_size(b.width, b.height) &&
           std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

} // namespace

TEST_CASE("a non-local means pass is its formula, whatever the bands and threads") {
    const int w = 53, h = 150;
    const auto data = make_plane(w, h, 21);
    const auto depth = make_depth(w, h);
    struct setting {
        int patch, search;
        bool with_depth;
    };
    // search radius 35 > 32, the band height: a pixel's sums come from three bands
    for (const setting c : {setting{1, 4, false}, setting{1, 7, true}, setting{2, 35, true}}) {
        CAPTURE(c.search);
        detail::nlm_pass_settings s{c.patch, c.search, 1.4, 4.0, 0.1, true};
        const detail::nlm_plane* z = c.with_depth ? &depth : nullptr;
        detail::nlm_plane one, two, five, no_variance;
        detail::nlm_pass(data, data, z, s, one, 1);
        detail::nlm_pass(data, data, z, s, two, 2);
        detail::nlm_pass(data, data, z, s, five, 5);
        s.variance = false;
        detail::nlm_pass(data, data, z, s, no_variance, 2);
        s.variance = true;
        CHECK(same_bits(one.value, two.value));
        CHECK(same_bits(one.value, five.value));
        CHECK(same_bits(one.variance, five.variance));
        CHECK(same_bits(one.value, no_variance.value));
        double worst = 0, worst_variance = 0;
        int checked = 0, nan_ok = 0;
        for (int y = 0; y < h; y += (c.search > 10 ? 3 : 1))
            for (int x = 0; x < w; ++x) {
                if (!(data.weight(x, y) > 0)) {
                    nan_ok += std::isnan(one.value(x, y));
                    continue;
                }
                const auto [ref, ref_variance] = reference_value(data, z, s, x, y);
                worst = std::fmax(worst, std::fabs(one.value(x, y) - ref));
                worst_variance =
                    std::fmax(worst_variance, std::fabs(one.variance(x, y) / ref_variance - 1.0));
                CHECK(std::isnan(no_variance.variance(x, y)));
                ++checked;
            }
        MESSAGE("patch radius " << c.patch << ", search radius " << c.search << ": " << checked
                                << " pixels, largest difference from the formula " << worst
                                << " m/s; of the variance, relative " << worst_variance);
        CHECK(checked > 2000);
        CHECK(nan_ok > 0);
        CHECK(worst < 2e-4); // float sums of values of a few m/s
        CHECK(worst_variance < 1e-4);
    }
}

TEST_CASE("denoising gives the same bits for 1, 2 and 5 threads, and its quality holds") {
    const int w = 128, h = 192; // the scene twice, one above the other: six bands
    const auto plane = make_plane(w, h, 33);
    const auto depth = make_depth(w, h);
    image_buffer<float> amplitude(w, h), velocity = plane.value;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            amplitude(x, y) =
                static_cast<float>(scene::amplitude(x % scene::width, y % scene::height));
            if (!(plane.weight(x, y) > 0)) velocity(x, y) = NAN;
        }
    const velocity_guides guides{amplitude.view(), depth.value.view()};
    const auto one = denoise_velocity(velocity.view(), guides, {}, 1);
    const auto two = denoise_velocity(velocity.view(), guides, {}, 2);
    const auto five = denoise_velocity(velocity.view(), guides, {}, 5);
    CHECK(same_bits(one.velocity, two.velocity));
    CHECK(same_bits(one.velocity, five.velocity));
    CHECK(one.noise_sigma == two.noise_sigma);
    // against the truth, over the usable pixels
    double before = 0, after = 0;
    int n = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (!std::isfinite(velocity(x, y))) {
                CHECK(std::isnan(one.velocity(x, y)));
                continue;
            }
            const double truth = scene::velocity(x % scene::width, y % scene::height);
            before += (velocity(x, y) - truth) * (velocity(x, y) - truth);
            after += (one.velocity(x, y) - truth) * (one.velocity(x, y) - truth);
            ++n;
        }
    before = std::sqrt(before / n);
    after = std::sqrt(after / n);
    MESSAGE("velocity RMSE " << before << " -> " << after << " m/s");
    CHECK(before > 2.0);
    CHECK(after < 0.2 * before);
}
