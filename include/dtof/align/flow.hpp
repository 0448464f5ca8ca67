#pragma once
// Dense optical flow between two images of one scene: coarse-to-fine,
// iteratively warped Lucas-Kanade with a Gaussian window, a weak zero-motion
// prior, and a median filter of the field after every level.
//
// Why this method for time-of-flight intensity images (A + B, 160 x 120 at
// a few ms between subframes): the textures are sparse (piecewise-constant
// albedo, smooth shading), the displacements a few pixels, most of a scene
// (the background) is still, and the errors that matter are at the edges of
// moving objects. A local window keeps a motion boundary within its radius
// (a global smoothness term such as Horn-Schunck's spreads it over the
// object and its surroundings); the pyramid reaches displacements of many
// pixels; the prior keeps what the data cannot determine (a flat area, the
// component along a straight edge) at rest instead of letting it inherit a
// neighbour's motion at a coarse level; the median removes outliers at
// occlusions. After each level a zero-motion test keeps a still background
// at rest where the flow found an alias of a periodic texture. Every step is
// a closed-form 2 x 2 solve per pixel: deterministic, no convergence test.
//
// Per level (coarsest first), `iterations` times (fewer at the finest
// levels, `finest_iterations`): warp the moving image by
// the current field u (bicubic, sample.hpp), form the mean gradient g of the reference
// and the warped image and the difference e = warped - reference, and solve
//     (<g g^T> + lambda I) du = -(<g e> + lambda u)
// with <.> the Gaussian-weighted mean over the window (the minimiser of the
// linearised <(e + g.du)^2> + lambda |u + du|^2); then u += du, each
// component of du limited to one pixel of that level. Pixels without data
// (NaN, or warped outside the frame) take no part in the means.
//
// The result is the displacement of each reference pixel into the moving
// image (flow_field.hpp), in pixels.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/view.hpp"
#include "flow_field.hpp"
#include "median.hpp"
#include "pyramid.hpp"
#include "row_loop.hpp"
#include "sample.hpp"

namespace dtof {

struct flow_options {
    /// Pyramid levels; 0: as many as keep the coarsest level's shorter side
    /// at least `min_level_px` pixels.
    int levels = 0;
    int min_level_px = 12;
    /// Gaussian window of the local fit, the same at every level [pixels of that level].
    double window_sigma_px = 2.0;
    int iterations = 5; ///< warps per level at the coarse levels
    /// Warps at the finest level; each level above takes one more, up to
    /// `iterations`. The field arrives at a fine level from the coarser one
    /// within a fraction of a pixel, so the fine levels (three quarters of the
    /// pixels at level 0 alone) need fewer warps than the coarse ones.
    int finest_iterations = 5;
    /// lambda [(image units / pixel)^2], the weight of the zero-motion prior
    /// against the window's mean squared gradient. Small against any real
    /// structure: for sqrt(A + B) images (flow_image_of_intensity) the shot
    /// noise alone gives about 0.06, the shading of a plain wall 0.01 to 0.1,
    /// a texture edge tens to hundreds. The bias it leaves is a fraction
    /// lambda / <g^2> of the displacement.
    double regularization = 1e-3;
    int median_radius = 2; ///< (2 r + 1)^2 median after each level; 0: none
    /// After each level, a pixel whose window matches the reference without
    /// moving at least as well as with its flow, within this relative margin
    /// of the squared difference, is set at rest (detail::prefer_rest).
    /// Negative: no such test.
    double rest_margin = 0.1;
};

namespace detail {

inline void check_flow_options(const flow_options& o) {
    auto bad = [](const std::string& what) { throw domain_error("estimate_flow: " + what); };
    if (o.levels < 0 || o.levels > 24)
        bad("levels = " + std::to_string(o.levels) +
            "; expected 0 (auto) to 24 (a 2^23-pixel image halved down to one pixel)");
    if (o.min_level_px < 4)
        bad("min_level_px = " + std::to_string(o.min_level_px) + "; expected >= 4");
    if (!(o.window_sigma_px >= 0.5) || !(o.window_sigma_px <= 16.0))
        bad("window_sigma_px = " + std::to_string(o.window_sigma_px) +
            "; expected 0.5 to 16 pixels");
    if (o.iterations < 1 || o.iterations > 100)
        bad("iterations = " + std::to_string(o.iterations) + "; expected 1 to 100");
    if (o.finest_iterations < 1 || o.finest_iterations > 100)
        bad("finest_iterations = " + std::to_string(o.finest_iterations) + "; expected 1 to 100");
    if (!(o.regularization > 0) || !std::isfinite(o.regularization))
        bad("regularization = " + std::to_string(o.regularization) + "; expected > 0");
    if (!std::isfinite(o.rest_margin))
        bad("rest_margin = " + std::to_string(o.rest_margin) + "; expected a number");
    if (o.median_radius < 0 || o.median_radius > 8)
        bad("median_radius = " + std::to_string(o.median_radius) + "; expected 0 to 8");
}

/// Separable Gaussian smoothing with zero padding (terms outside the frame
/// count as absent, like pixels without data).
class gaussian_window {
  public:
    explicit gaussian_window(double sigma) {
        const int r = static_cast<int>(std::ceil(3.0 * sigma));
        for (int t = -r; t <= r; ++t)
            taps_.push_back(static_cast<float>(std::exp(-0.5 * t * t / (sigma * sigma))));
        for (float t : taps_)
            splats_.push_back(splat4(t));
    }
    /// Smooths the w x h plane `v` (dense rows) in place; `scratch` is reused storage.
    void apply(std::vector<float>& v, int w, int h, std::vector<float>& scratch) const {
        const int r = static_cast<int>(taps_.size() / 2);
        const std::size_t W = static_cast<std::size_t>(w), W4 = round_up_4(W);
        const std::size_t n = W * static_cast<std::size_t>(h);
        // rows along x: each row copied between r + 4 zeros either side
        scratch.resize(n + W4 + 2 * static_cast<std::size_t>(r) + 8);
        float* padded = scratch.data() + n;
        std::fill(padded, padded + W4 + 2 * static_cast<std::size_t>(r) + 8, 0.0f);
        float* rowbuf = line_.data();
        if (line_.size() < W4) {
            line_.resize(W4);
            rowbuf = line_.data();
        }
        for (int y = 0; y < h; ++y) {
            float* row = v.data() + static_cast<std::size_t>(y) * W;
            std::copy(row, row + w, padded + r);
            // the taps are symmetric: pairs of terms share one product
            for (std::size_t x = 0; x < W4; x += 4) {
                const float* c = padded + x + static_cast<std::size_t>(r);
                f32x4 s = splats_[static_cast<std::size_t>(r)] * load4(c);
                for (int t = 1; t <= r; ++t)
                    s += splats_[static_cast<std::size_t>(r + t)] * (load4(c - t) + load4(c + t));
                store4(rowbuf + x, s);
            }
            std::copy(rowbuf, rowbuf + w, scratch.data() + static_cast<std::size_t>(y) * W);
        }
        // columns along y, four columns at a time, terms outside the frame absent
        const std::size_t x4 = W & ~static_cast<std::size_t>(3);
        for (int y = 0; y < h; ++y) {
            const int t0 = std::max(-r, -y), t1 = std::min(r, h - 1 - y);
            float* out = v.data() + static_cast<std::size_t>(y) * W;
            const float* centre = scratch.data() + static_cast<std::size_t>(y) * W;
            const std::ptrdiff_t S = static_cast<std::ptrdiff_t>(W);
            if (t0 == -r && t1 == r) {
                for (std::size_t x = 0; x < x4; x += 4) {
                    const float* c = centre + x;
                    f32x4 s = splats_[static_cast<std::size_t>(r)] * load4(c);
                    for (int t = 1; t <= r; ++t)
                        s += splats_[static_cast<std::size_t>(r + t)] *
                             (load4(c - t * S) + load4(c + t * S));
                    store4(out + x, s);
                }
            } else {
                for (std::size_t x = 0; x < x4; x += 4) {
                    f32x4 s = splat4(0.0f);
                    for (int t = t0; t <= t1; ++t)
                        s += splats_[static_cast<std::size_t>(t + r)] *
                             load4(centre + t * S + static_cast<std::ptrdiff_t>(x));
                    store4(out + x, s);
                }
            }
            for (std::size_t x = x4; x < W; ++x) {
                float s = 0.0f;
                for (int t = t0; t <= t1; ++t)
                    s += taps_[static_cast<std::size_t>(t + r)] *
                         scratch[static_cast<std::size_t>(y + t) * W + x];
                out[x] = s;
            }
        }
    }

  private:
    std::vector<float> taps_;
    std::vector<f32x4> splats_; ///< each tap in four lanes, for the row loops
    mutable std::vector<float> line_;
};

/// Central difference along x or y; NaN at the frame's border or next to no data.
inline float central_difference(const image_buffer<float>& img, int x, int y, bool along_x) {
    const int w = img.width, h = img.height;
    if (along_x) {
        if (x == 0 || x == w - 1) return std::numeric_limits<float>::quiet_NaN();
        return 0.5f * (img(x + 1, y) - img(x - 1, y));
    }
    if (y == 0 || y == h - 1) return std::numeric_limits<float>::quiet_NaN();
    return 0.5f * (img(x, y + 1) - img(x, y - 1));
}

/// Storage reused by every level and iteration of a flow (no allocation
/// inside the loops): the window sums, the reference's gradients, the warped image.
struct flow_workspace {
    std::vector<float> gxx, gxy, gyy, gxe, gye, count, scratch, ref_gx, ref_gy, warped;
    image_buffer<float> median; ///< the median of one flow component
    /// The sums of `count` where every pixel has data ([0]: the pixels off the
    /// frame's border, where the gradients are defined; [1]: every pixel), for
    /// a frame_w[k] x frame_h[k] level.
    std::vector<float> frame_count[2];
    int frame_w[2] = {0, 0}, frame_h[2] = {0, 0};
    void size_for(std::size_t n) {
        for (auto* v : {&gxx, &gxy, &gyy, &gxe, &gye, &count, &ref_gx, &ref_gy, &warped})
            v->resize(n);
    }
    /// frame_count[k] for a w x h level.
    const float* frame_count_for(int k, int w, int h, const gaussian_window& window) {
        auto& c = frame_count[k];
        if (frame_w[k] != w || frame_h[k] != h) {
            c.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 1.0f);
            if (k == 0)
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x)
                        if (x == 0 || y == 0 || x == w - 1 || y == h - 1)
                            c[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                              static_cast<std::size_t>(x)] = 0.0f;
            window.apply(c, w, h, scratch);
            frame_w[k] = w;
            frame_h[k] = h;
        }
        return c.data();
    }
};

/// `image` warped by u with sample_cubic (in floats) into `out` (w x h, dense).
inline void warp_cubic(const image_buffer<float>& image, const flow_field& u, float* out) {
    const int w = image.width, h = image.height;
    for (int y = 0; y < h; ++y) {
        const float* dx = u.dx.row(y);
        const float* dy = u.dy.row(y);
        float* o = out + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
        for (int x = 0; x < w; ++x)
            o[x] = sample_cubic_float(image.view(), static_cast<float>(x) + dx[x],
                                      static_cast<float>(y) + dy[x]);
    }
}

/// Warps at pyramid level `level` (0: the finest).
inline int iterations_at(const flow_options& o, int level) {
    return std::min(o.iterations, o.finest_iterations + level);
}

/// The iterated Lucas-Kanade refinement of `u` at one level (`iterations` warps).
inline void refine_level(const image_buffer<float>& ref, const image_buffer<float>& moving,
                         flow_field& u, const flow_options& o, int iterations,
                         const gaussian_window& window, flow_workspace& ws) {
    const int w = ref.width, h = ref.height;
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    ws.size_for(n);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
            ws.ref_gx[i] = central_difference(ref, x, y, true);
            ws.ref_gy[i] = central_difference(ref, x, y, false);
        }
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    for (int it = 0; it < iterations; ++it) {
        warp_cubic(moving, u, ws.warped.data());
        // every pixel off the border has data: the count's sums are frame_count[0]
        bool complete = true;
        for (int y = 0; y < h; ++y) {
            const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
            const float* wp = ws.warped.data() + row;
            const float* up = y > 0 ? wp - w : nullptr;
            const float* down = y + 1 < h ? wp + w : nullptr;
            const float* rp = ref.row(y);
            auto one = [&](int x) {
                const std::size_t i = row + static_cast<std::size_t>(x);
                // central differences of the warped image, NaN at the border
                const float wgx = x > 0 && x + 1 < w ? 0.5f * (wp[x + 1] - wp[x - 1]) : nan;
                const float wgy = up && down ? 0.5f * (down[x] - up[x]) : nan;
                const float gx = 0.5f * (ws.ref_gx[i] + wgx);
                const float gy = 0.5f * (ws.ref_gy[i] + wgy);
                const float e = wp[x] - rp[x];
                if (!std::isfinite(gx) || !std::isfinite(gy) || !std::isfinite(e)) {
                    ws.gxx[i] = ws.gxy[i] = ws.gyy[i] = ws.gxe[i] = ws.gye[i] = ws.count[i] = 0.0f;
                    if (x > 0 && y > 0 && x + 1 < w && y + 1 < h) complete = false;
                    return;
                }
                ws.gxx[i] = gx * gx;
                ws.gxy[i] = gx * gy;
                ws.gyy[i] = gy * gy;
                ws.gxe[i] = gx * e;
                ws.gye[i] = gy * e;
                ws.count[i] = 1.0f;
            };
            int x = 0;
            if (up && down) {
                one(0);
                // four interior pixels at a time, the same operations as one()
                const f32x4 half = splat4(0.5f), zero = splat4(0.0f);
                for (x = 1; x + 4 < w; x += 4) {
                    const std::size_t i = row + static_cast<std::size_t>(x);
                    const f32x4 wgx = half * (load4(wp + x + 1) - load4(wp + x - 1));
                    const f32x4 wgy = half * (load4(down + x) - load4(up + x));
                    const f32x4 gx = half * (load4(&ws.ref_gx[i]) + wgx);
                    const f32x4 gy = half * (load4(&ws.ref_gy[i]) + wgy);
                    const f32x4 e = load4(wp + x) - load4(rp + x);
                    // finite: v - v is 0 (NaN for NaN and the infinities)
                    const i32x4 ok = ((gx - gx) == zero) & ((gy - gy) == zero) & ((e - e) == zero);
                    if (!(ok[0] & ok[1] & ok[2] & ok[3])) complete = false;
                    store4(&ws.gxx[i], select4(ok, gx * gx, zero));
                    store4(&ws.gxy[i], select4(ok, gx * gy, zero));
                    store4(&ws.gyy[i], select4(ok, gy * gy, zero));
                    store4(&ws.gxe[i], select4(ok, gx * e, zero));
                    store4(&ws.gye[i], select4(ok, gy * e, zero));
                    store4(&ws.count[i], select4(ok, splat4(1.0f), zero));
                }
            }
            for (; x < w; ++x)
                one(x);
        }
        for (auto* v : {&ws.gxx, &ws.gxy, &ws.gyy, &ws.gxe, &ws.gye})
            window.apply(*v, w, h, ws.scratch);
        if (!complete) window.apply(ws.count, w, h, ws.scratch);
        const float* count = complete ? ws.frame_count_for(0, w, h, window) : ws.count.data();
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
                // a window with (almost) no data keeps the current estimate
                if (!(count[i] > 0.05f)) continue;
                // two divisions instead of seven: reciprocals in double, whose
                // rounding is far below the float of the result
                const double ic = 1.0 / count[i];
                const double a = ws.gxx[i] * ic + o.regularization, b = ws.gxy[i] * ic,
                             d = ws.gyy[i] * ic + o.regularization;
                // the prior pulls the total displacement, not the step, to zero
                const double bx = ws.gxe[i] * ic + o.regularization * u.dx(x, y),
                             by = ws.gye[i] * ic + o.regularization * u.dy(x, y);
                const double id = 1.0 / (a * d - b * b);
                double ux = -(d * bx - b * by) * id, uy = -(a * by - b * bx) * id;
                ux = std::clamp(ux, -1.0, 1.0);
                uy = std::clamp(uy, -1.0, 1.0);
                u.dx(x, y) += static_cast<float>(ux);
                u.dy(x, y) += static_cast<float>(uy);
            }
    }
}

/// The zero-motion test: where the still image matches the reference
/// (window mean of the squared difference) at least as well as the image
/// warped by u, within `rest_margin`, u is set to zero. A periodic texture at
/// rest (a checkerboard wall) matches itself at every multiple of its
/// period; a coarse level, where that texture is blurred away, can hand it
/// a neighbour's motion, and the local refinement then settles on the alias.
inline void prefer_rest(const image_buffer<float>& ref, const image_buffer<float>& moving,
                        flow_field& u, const flow_options& o, const gaussian_window& window,
                        flow_workspace& ws) {
    const int w = ref.width, h = ref.height;
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    ws.size_for(n);
    auto& moved = ws.gxx;
    auto& still = ws.gxy;
    bool complete = true;
    warp_cubic(moving, u, ws.warped.data());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
            const float e_moved = ws.warped[i] - ref(x, y);
            const float e_still = moving(x, y) - ref(x, y);
            if (!std::isfinite(e_moved) || !std::isfinite(e_still)) {
                moved[i] = still[i] = ws.count[i] = 0.0f;
                complete = false;
                continue;
            }
            moved[i] = e_moved * e_moved;
            still[i] = e_still * e_still;
            ws.count[i] = 1.0f;
        }
    for (auto* v : {&moved, &still})
        window.apply(*v, w, h, ws.scratch);
    if (!complete) window.apply(ws.count, w, h, ws.scratch);
    const float* count = complete ? ws.frame_count_for(1, w, h, window) : ws.count.data();
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
            if (count[i] > 0.05f && still[i] <= (1.0 + o.rest_margin) * moved[i])
                u.dx(x, y) = u.dy(x, y) = 0.0f;
        }
}

/// The flow between two pyramids of the same sizes (build_pyramid, `levels` levels).
inline flow_field estimate_flow_on_pyramids(const std::vector<image_buffer<float>>& ref,
                                            const std::vector<image_buffer<float>>& mov,
                                            const flow_options& options,
                                            flow_workspace* workspace = nullptr) {
    const int levels = static_cast<int>(ref.size());
    const gaussian_window window(options.window_sigma_px);
    flow_workspace own;
    flow_workspace& ws = workspace ? *workspace : own;
    ws.size_for(ref.front().pixel_count());
    flow_field u;
    for (int l = levels - 1; l >= 0; --l) {
        const auto& r = ref[static_cast<std::size_t>(l)];
        if (l == levels - 1) {
            u = flow_field(r.width, r.height);
        } else {
            flow_field finer;
            finer.dx = upsample_double(u.dx.view(), r.width, r.height, 2.0f);
            finer.dy = upsample_double(u.dy.view(), r.width, r.height, 2.0f);
            u = std::move(finer);
        }
        refine_level(r, mov[static_cast<std::size_t>(l)], u, options,
                     detail::iterations_at(options, l), window, ws);
        if (options.rest_margin >= 0)
            prefer_rest(r, mov[static_cast<std::size_t>(l)], u, options, window, ws);
        if (options.median_radius > 0) {
            median_filtered_into(u.dx.view(), options.median_radius, ws.median);
            std::swap(u.dx, ws.median);
            median_filtered_into(u.dy.view(), options.median_radius, ws.median);
            std::swap(u.dy, ws.median);
        }
    }
    return u;
}

/// Checks what estimate_flow needs of its images.
inline void check_flow_images(image_view<const float> reference, image_view<const float> moving) {
    require_same_size(reference, "estimate_flow: reference", moving, "moving image");
    const int w = reference.width, h = reference.height;
    if (w < 3 || h < 3)
        throw domain_error("estimate_flow: the images are " + std::to_string(w) + " x " +
                           std::to_string(h) + " pixels; the gradients need at least 3 x 3");
}

} // namespace detail

/// Pyramid levels `estimate_flow` uses for a w x h image.
inline int flow_levels(int w, int h, const flow_options& o = {}) {
    if (o.levels > 0) return o.levels;
    int levels = 1;
    for (int s = std::min(w, h); s / 2 >= o.min_level_px; s /= 2)
        ++levels;
    return levels;
}

/// The displacement of every reference pixel into `moving` [pixels] (see the
/// file comment). Both images the same size; NaN marks pixels without data.
inline flow_field estimate_flow(image_view<const float> reference, image_view<const float> moving,
                                const flow_options& options = {}) {
    detail::check_flow_images(reference, moving);
    detail::check_flow_options(options);
    const int levels = flow_levels(reference.width, reference.height, options);
    return detail::estimate_flow_on_pyramids(build_pyramid(reference, levels),
                                             build_pyramid(moving, levels), options);
}

} // namespace dtof
