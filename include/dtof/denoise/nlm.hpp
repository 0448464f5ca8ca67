#pragma once
// One non-local means pass (Buades, Coll and Morel 2005), for maps whose
// pixels have known, unequal noise variances. Pixel p becomes the weighted
// mean of the pixels q of its search window,
//     out_p = sum_q s(p, q) w_q x_q / sum_q s(p, q) w_q,
// w_q the inverse-variance weight of x_q, and the similarity
//     s(p, q) = exp(-2 max(D(p, q) - 1, 0) / strength^2),
//     D(p, q) = patch mean over j of (g_{p+j} - g_{q+j})^2 / (v_{p+j} + v_{q+j}),
// which is the classic exp(-max(d^2 - 2 sigma^2, 0) / h^2), h = strength sigma,
// once every squared difference of the guide g is scaled by its own variance
// v (D is 1 on average for two patches of the same truth). Patch terms
// outside the map or at unusable pixels are left out of the mean.
//
// An optional depth guide z multiplies s by exp(-(z_p - z_q)^2 / (2 h_z^2)):
// a range kernel on the depths of the two pixels themselves (as in a joint
// bilateral filter), h_z between the depth noise and the separation of
// objects. Comparing whole depth patches instead makes every pixel at a
// corner of an object unique (its patch straddles two depths in a pattern no
// other pixel shares), so corners would not be denoised at all; the centre
// term only asks "same object?" and leaves the pattern to the velocity patches.
//
// The patch sums for each search offset are separable box sums over the
// pair terms, a few rows at a time, so the cost is O(pixels x search window
// x (2 r + 1)) with every loop a plain row loop the compiler vectorizes. The
// result carries its variance sigma^2 sum_q s^2 w_q / (sum_q s w_q)^2 (the
// similarities taken as fixed), which a following pass uses as its guide
// variance. The means are accumulated as offsets from the pixel's own value
// (out_p = x_p + sum_q s w_q (x_q - x_p) / sum_q s w_q): the same mean, but
// in single precision a constant field stays exactly constant.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "../align/row_loop.hpp"
#include "../core/parallel.hpp"
#include "../core/view.hpp"

namespace dtof::detail {

/// A w x h map with what a pass needs about each pixel; the size is that of
/// `value` (the other maps are empty or of the same size).
struct nlm_plane {
    image_buffer<float> value;    ///< x (data) or g (guide)
    image_buffer<float> variance; ///< absolute variance; only read for guides
    image_buffer<float> weight;   ///< inverse-variance weight of data; 0 = unusable
    int width() const { return value.width; }
    int height() const { return value.height; }
    std::size_t size() const { return value.pixel_count(); }
};

struct nlm_pass_settings {
    int patch_radius = 1;
    int search_radius = 7;
    double strength = 1.0;
    double sigma2 = 1.0;      ///< variance of data at unit weight
    double depth_scale = 0.1; ///< h_z [m] of the depth guide
    /// false: out.variance is left NaN (a last pass, whose variance no pass uses),
    /// which saves a sum per pair.
    bool variance = true;
};

/// One pass: averages `data` with similarities computed on `guide` (and the
/// values of `depth`, if not null; a NaN depth drops the depth term of its
/// pairs). `guide` must have a variance for every usable pixel. Writes
/// out.value and out.variance; out.weight = data.weight.
///
/// s(p, q) = s(q, p): the patch pairs of D(q, p) are those of D(p, q), so each
/// offset o and its opposite are handled together, half the search window.
/// `threads` share out bands of rows; the result is the same for any count.
inline void nlm_pass(const nlm_plane& data, const nlm_plane& guide, const nlm_plane* depth,
                     const nlm_pass_settings& s, nlm_plane& out, int threads = 1) {
    const int w = data.width(), h = data.height();
    // A squared difference this far beyond its variance already makes s = 0; the
    // clamp keeps the sums finite.
    constexpr float term_limit = 1e6f;
    const float scale = static_cast<float>(2.0 / (s.strength * s.strength));
    const float depth_norm = static_cast<float>(1.0 / (2.0 * s.depth_scale * s.depth_scale));
    const int R = s.search_radius, P = s.patch_radius, rows = 2 * P + 1;
    // Padded maps: pixel (x, y) at row y, column x + pad, rows `stride` apart,
    // every row loop over W4 (or T4) columns, multiples of 4. Padding is unusable
    // (mask 0) with neutral values, so pairs reaching outside the map add zero
    // and products with the mask never meet a NaN.
    const std::size_t W = static_cast<std::size_t>(w), W4 = round_up_4(W);
    const std::size_t T4 = round_up_4(W4 + 2 * static_cast<std::size_t>(P));
    const std::size_t pad = static_cast<std::size_t>(R + P);
    const std::size_t stride = round_up_4(T4 + 2 * pad);
    const std::size_t total = stride * static_cast<std::size_t>(h) + stride;
    std::vector<float> mask(total, 0.0f), value(total, 0.0f), weight(total, 0.0f), g(total, 0.0f),
        gv(total, 1.0f), z, zmask;
    auto at = [&](int x, int y) {
        return static_cast<std::size_t>(y) * stride + pad + static_cast<std::size_t>(x);
    };
    if (depth) {
        z.assign(total, 0.0f);
        zmask.assign(total, 0.0f);
    }
    // the padded maps, row by row (each row written by one thread)
    parallel_rows(h, threads, {}, [&](int y) {
        for (int x = 0; x < w; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x);
            const std::size_t k = at(x, y);
            if (depth) {
                const float zi = depth->value.pixels[i];
                if (std::isfinite(zi)) {
                    z[k] = zi;
                    zmask[k] = 1.0f;
                }
            }
            if (!(data.weight.pixels[i] > 0)) continue;
            mask[k] = 1.0f;
            value[k] = data.value.pixels[i];
            weight[k] = data.weight.pixels[i];
            g[k] = guide.value.pixels[i];
            gv[k] = guide.variance.pixels[i];
        }
    });
    // Bands of output rows, fixed whatever the thread count, each band done by
    // one thread into accumulators of its own: its rows (the pixel itself has
    // similarity 1 and adds nothing to num) and the R rows below, where its
    // pairs' q pixels may lie. The bands' sums are added in band order at the
    // end, so the result does not depend on the threads.
    constexpr int strip = 8, band_rows = 4 * strip;
    const int bands = (h + band_rows - 1) / band_rows;
    struct band_sums {
        std::vector<float> num, den, sq;
    };
    std::vector<band_sums> sums(static_cast<std::size_t>(bands));
    parallel_rows(bands, threads, {}, [&](int band) {
        const int b0 = band * band_rows, b1 = std::min(h, b0 + band_rows);
        const std::size_t base = static_cast<std::size_t>(b0) * stride;
        const std::size_t own = static_cast<std::size_t>(b1 - b0) * stride;
        const std::size_t size = static_cast<std::size_t>(std::min(h, b1 + R) - b0) * stride;
        band_sums& acc = sums[static_cast<std::size_t>(band)];
        acc.num.assign(size, 0.0f);
        acc.den.assign(size, 0.0f);
        std::copy(weight.begin() + static_cast<std::ptrdiff_t>(base),
                  weight.begin() + static_cast<std::ptrdiff_t>(base + own), acc.den.begin());
        if (s.variance) acc.sq = acc.den;
        float* const num = acc.num.data();
        float* const den = acc.den.data();
        float* const sq = acc.sq.data();
        // per pair row: the terms (P columns either side), their horizontal box
        // sums (a ring of 2 P + 1 rows), and the patch sums of one output row
        std::vector<float> term(T4 + 4 * static_cast<std::size_t>(P)), count(term.size()),
            ring_term(static_cast<std::size_t>(rows) * W4), ring_count(ring_term.size());
        std::vector<const float*> slots_term(static_cast<std::size_t>(rows)),
            slots_count(slots_term.size());
        // Strips of output rows, every offset for one strip before the next: the
        // strip's rows of every map stay in the cache across the offsets.
        for (int y0 = b0; y0 < b1; y0 += strip)
            for (int oy = 0; oy <= R; ++oy)
                for (int ox = -R; ox <= R; ++ox) {
                    if (oy == 0 && ox <= 0) continue; // the other half is the opposite offsets
                    const std::ptrdiff_t shift =
                        static_cast<std::ptrdiff_t>(oy) * static_cast<std::ptrdiff_t>(stride) + ox;
                    const int pair_rows = h - oy; // rows a with a + o inside the map
                    const int y_end = std::min(std::min(y0 + strip, b1), pair_rows);
                    if (y0 >= y_end) continue;
                    // the horizontal box sums of pair row r into its ring slot
                    auto horizontal = [&](int r) {
                        const std::size_t a0 = static_cast<std::size_t>(r) * stride + pad -
                                               static_cast<std::size_t>(P);
                        const std::size_t c0 =
                            static_cast<std::size_t>(static_cast<std::ptrdiff_t>(a0) + shift);
                        for (std::size_t k = 0; k < T4; k += 4) {
                            const f32x4 d = load4(&g[a0 + k]) - load4(&g[c0 + k]);
                            const f32x4 m = load4(&mask[a0 + k]) * load4(&mask[c0 + k]);
                            const f32x4 t = d * d / (load4(&gv[a0 + k]) + load4(&gv[c0 + k]));
                            store4(&term[k], m * min4(t, splat4(term_limit)));
                            store4(&count[k], m);
                        }
                        float* rt = ring_term.data() + static_cast<std::size_t>(r % rows) * W4;
                        float* rc = ring_count.data() + static_cast<std::size_t>(r % rows) * W4;
                        for (std::size_t x = 0; x < W4; x += 4) {
                            f32x4 st = load4(&term[x]), sc = load4(&count[x]);
                            for (int j = 1; j < rows; ++j) {
                                st += load4(&term[x + static_cast<std::size_t>(j)]);
                                sc += load4(&count[x + static_cast<std::size_t>(j)]);
                            }
                            store4(rt + x, st);
                            store4(rc + x, sc);
                        }
                    };
                    for (int r = std::max(0, y0 - P); r < std::min(y0 + P, pair_rows); ++r)
                        horizontal(r);
                    for (int y = y0; y < y_end; ++y) {
                        if (y + P < pair_rows) horizontal(y + P);
                        // patch sums: rows y - P .. y + P of the pair rows (zero beyond)
                        const int r0 = std::max(0, y - P), r1 = std::min(pair_rows - 1, y + P);
                        const int n_slots = r1 - r0 + 1;
                        for (int r = r0; r <= r1; ++r) {
                            const std::size_t slot = static_cast<std::size_t>(r % rows) * W4;
                            slots_term[static_cast<std::size_t>(r - r0)] = ring_term.data() + slot;
                            slots_count[static_cast<std::size_t>(r - r0)] =
                                ring_count.data() + slot;
                        }
                        const std::size_t p0 = at(0, y);
                        const std::size_t q0 =
                            static_cast<std::size_t>(static_cast<std::ptrdiff_t>(p0) + shift);
                        const std::size_t pl = p0 - base, ql = q0 - base; // in the band's sums
                        for (std::size_t k = 0; k < W4; k += 4) {
                            f32x4 st = splat4(0.0f), sc = splat4(0.0f);
                            for (int j = 0; j < n_slots; ++j) {
                                st += load4(slots_term[static_cast<std::size_t>(j)] + k);
                                sc += load4(slots_count[static_cast<std::size_t>(j)] + k);
                            }
                            // the count is >= 1 (the centre pair) wherever the pair is usable
                            f32x4 e =
                                splat4(scale) *
                                max4(st / max4(sc, splat4(1.0f)) - splat4(1.0f), splat4(0.0f));
                            if (depth) {
                                const f32x4 dz = load4(&z[p0 + k]) - load4(&z[q0 + k]);
                                e += load4(&zmask[p0 + k]) * load4(&zmask[q0 + k]) * dz * dz *
                                     splat4(depth_norm);
                            }
                            const f32x4 sim = load4(&mask[p0 + k]) * load4(&mask[q0 + k]) *
                                              exp_negative4(min4(e, splat4(100.0f)));
                            // p's sums, then q's (stored before q's are loaded: with oy = 0
                            // the two may be the same pixels)
                            const f32x4 dv = load4(&value[q0 + k]) - load4(&value[p0 + k]);
                            const f32x4 sw = sim * load4(&weight[q0 + k]);
                            store4(num + pl + k, load4(num + pl + k) + sw * dv);
                            store4(den + pl + k, load4(den + pl + k) + sw);
                            if (s.variance) store4(sq + pl + k, load4(sq + pl + k) + sim * sw);
                            const f32x4 sp = sim * load4(&weight[p0 + k]);
                            store4(num + ql + k, load4(num + ql + k) - sp * dv);
                            store4(den + ql + k, load4(den + ql + k) + sp);
                            if (s.variance) store4(sq + ql + k, load4(sq + ql + k) + sim * sp);
                        }
                    }
                }
    });
    out.value = image_buffer<float>(w, h, std::numeric_limits<float>::quiet_NaN());
    out.variance = image_buffer<float>(w, h, std::numeric_limits<float>::quiet_NaN());
    out.weight = data.weight;
    const float sigma2 = static_cast<float>(s.sigma2);
    parallel_rows(h, threads, {}, [&](int y) {
        // the bands holding sums of row y, in band order
        const int first = y >= R ? (y - R) / band_rows : 0, last = y / band_rows;
        for (int x = 0; x < w; ++x) {
            const std::size_t k = at(x, y);
            if (!(mask[k] > 0)) continue;
            float n = 0.0f, d = 0.0f, q = 0.0f;
            for (int b = first; b <= last; ++b) {
                const band_sums& acc = sums[static_cast<std::size_t>(b)];
                const std::size_t i = k - static_cast<std::size_t>(b * band_rows) * stride;
                n += acc.num[i];
                d += acc.den[i];
                if (s.variance) q += acc.sq[i];
            }
            if (!(d > 0)) continue;
            out.value(x, y) = value[k] + n / d;
            if (s.variance) out.variance(x, y) = sigma2 * q / (d * d);
        }
    });
}

} // namespace dtof::detail
