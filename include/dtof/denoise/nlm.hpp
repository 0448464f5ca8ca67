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
// The patch sums for each search offset come from an integral image, so the
// cost is O(pixels x search window) whatever the patch size (Darbon et al.
// 2008). The result carries its variance sigma^2 sum_q s^2 w_q / (sum_q s w_q)^2
// (the similarities taken as fixed), which a following pass uses as its
// guide variance.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "../core/view.hpp"

namespace dtof::detail {

/// A w x h map of doubles with what a pass needs about each pixel; the size
/// is that of `value` (the other maps are empty or of the same size).
struct nlm_plane {
    image_buffer<double> value;    ///< x (data) or g (guide)
    image_buffer<double> variance; ///< absolute variance; only read for guides
    image_buffer<double> weight;   ///< inverse-variance weight of data; 0 = unusable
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
};

/// Summed-area table of w x h terms: box sums in four reads.
class integral_image {
  public:
    integral_image(int w, int h)
        : stride_(static_cast<std::size_t>(w) + 1),
          sum_(stride_ * (static_cast<std::size_t>(h) + 1), 0.0) {}
    /// Builds from terms t, row-major w x h.
    void build(const double* t, int w, int h) {
        for (int y = 0; y < h; ++y) {
            const double* row = t + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
            const double* above = sum_.data() + static_cast<std::size_t>(y) * stride_;
            double* here = sum_.data() + static_cast<std::size_t>(y + 1) * stride_;
            double run = 0.0;
            for (int x = 0; x < w; ++x) {
                run += row[x];
                here[x + 1] = above[x + 1] + run;
            }
        }
    }
    /// Sum over [x0, x1] x [y0, y1] (inclusive, inside the map).
    double box(int x0, int y0, int x1, int y1) const {
        const double* top = sum_.data() + static_cast<std::size_t>(y0) * stride_;
        const double* bottom = sum_.data() + static_cast<std::size_t>(y1 + 1) * stride_;
        return bottom[x1 + 1] - bottom[x0] - top[x1 + 1] + top[x0];
    }

  private:
    std::size_t stride_;
    std::vector<double> sum_;
};

/// One pass: averages `data` with similarities computed on `guide` (and the
/// values of `depth`, if not null; a NaN depth drops the depth term of its
/// pairs). `guide` must have a variance for every usable pixel. Writes
/// out.value and out.variance; out.weight = data.weight.
///
/// s(p, q) = s(q, p): the patch pairs of D(q, p) are those of D(p, q), so each
/// offset o and its opposite are handled together, half the search window.
inline void nlm_pass(const nlm_plane& data, const nlm_plane& guide, const nlm_plane* depth,
                     const nlm_pass_settings& s, nlm_plane& out) {
    const int w = data.width(), h = data.height();
    const std::size_t n = data.size();
    // A squared difference this far beyond its variance already makes s = 0; the
    // clamp keeps the integral images finite and their sums exact enough.
    constexpr double term_limit = 1e6;
    const double scale = 2.0 / (s.strength * s.strength);
    const double depth_norm = 1.0 / (2.0 * s.depth_scale * s.depth_scale);
    const double* value = data.value.data();
    const double* weight = data.weight.data();
    const double* g = guide.value.data();
    const double* gv = guide.variance.data();
    const double* z = depth ? depth->value.data() : nullptr;
    std::vector<double> num(n, 0.0), den(n, 0.0), sq(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
        if (weight[i] > 0) { // the pixel itself, similarity 1
            num[i] = weight[i] * value[i];
            den[i] = weight[i];
            sq[i] = weight[i];
        }
    std::vector<double> term(n), count(n);
    integral_image term_sum(w, h), count_sum(w, h);
    const int R = s.search_radius, P = s.patch_radius;
    for (int oy = 0; oy <= R; ++oy)
        for (int ox = -R; ox <= R; ++ox) {
            if (oy == 0 && ox <= 0) continue; // the other half is the opposite offsets
            const std::ptrdiff_t shift = static_cast<std::ptrdiff_t>(oy) * w + ox;
            // pair terms t(a) for (a, a + o); zero where a + o is outside or unusable
            std::fill(term.begin(), term.end(), 0.0);
            std::fill(count.begin(), count.end(), 0.0);
            for (int y = 0; y + oy < h; ++y) {
                const int x_lo = std::max(0, -ox), x_hi = std::min(w, w - ox);
                for (int x = x_lo; x < x_hi; ++x) {
                    const std::size_t a =
                        static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                        static_cast<std::size_t>(x);
                    const std::size_t b =
                        static_cast<std::size_t>(static_cast<std::ptrdiff_t>(a) + shift);
                    if (!(weight[a] > 0) || !(weight[b] > 0)) continue;
                    const double d = g[a] - g[b];
                    term[a] = std::min(d * d / (gv[a] + gv[b]), term_limit);
                    count[a] = 1.0;
                }
            }
            term_sum.build(term.data(), w, h);
            count_sum.build(count.data(), w, h);
            for (int y = 0; y + oy < h; ++y) {
                const int y0 = std::max(y - P, 0), y1 = std::min(y + P, h - 1);
                const int x_lo = std::max(0, -ox), x_hi = std::min(w, w - ox);
                for (int x = x_lo; x < x_hi; ++x) {
                    const std::size_t p =
                        static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                        static_cast<std::size_t>(x);
                    const std::size_t q =
                        static_cast<std::size_t>(static_cast<std::ptrdiff_t>(p) + shift);
                    if (!(weight[p] > 0) || !(weight[q] > 0)) continue;
                    const int x0 = std::max(x - P, 0), x1 = std::min(x + P, w - 1);
                    const double c = count_sum.box(x0, y0, x1, y1); // >= 1: the centre pair
                    double exponent = scale * std::max(term_sum.box(x0, y0, x1, y1) / c - 1.0, 0.0);
                    if (z) {
                        const double dz = z[p] - z[q];
                        if (std::isfinite(dz)) exponent += dz * dz * depth_norm;
                    }
                    const double sim = std::exp(-exponent);
                    const double sp = sim * weight[p], sqw = sim * weight[q];
                    num[p] += sqw * value[q];
                    den[p] += sqw;
                    sq[p] += sim * sqw;
                    num[q] += sp * value[p];
                    den[q] += sp;
                    sq[q] += sim * sp;
                }
            }
        }
    out.value = image_buffer<double>(w, h, std::numeric_limits<double>::quiet_NaN());
    out.variance = image_buffer<double>(w, h, std::numeric_limits<double>::quiet_NaN());
    out.weight = data.weight;
    double* out_value = out.value.data();
    double* out_variance = out.variance.data();
    for (std::size_t i = 0; i < n; ++i)
        if (den[i] > 0) {
            out_value[i] = num[i] / den[i];
            out_variance[i] = s.sigma2 * sq[i] / (den[i] * den[i]);
        }
}

} // namespace dtof::detail
