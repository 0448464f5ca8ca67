#pragma once
// Coarse-to-fine image pyramids for the flow. Each level is the finer one
// smoothed by the 5-tap binomial kernel (1 4 6 4 1) / 16 in x and y, then
// every second pixel kept: coarse pixel (X, Y) sits at fine pixel (2X, 2Y),
// so a displacement of d coarse pixels is 2 d fine pixels. Non-finite pixels
// (no data) are left out of the smoothing, which renormalises over the
// finite ones; a coarse pixel that would rest on less than half of the
// kernel's weight is itself no data (NaN).
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "../core/view.hpp"
#include "sample.hpp"

namespace dtof {

namespace detail {

/// One separable pass of the binomial kernel along x (horizontal) or y,
/// renormalised over finite pixels; `weight` carries the kernel mass used.
inline void binomial_pass(const image_buffer<float>& in, const image_buffer<float>& in_weight,
                          bool horizontal, image_buffer<float>& out,
                          image_buffer<float>& out_weight) {
    static constexpr std::array<float, 5> k{1.0f / 16, 4.0f / 16, 6.0f / 16, 4.0f / 16, 1.0f / 16};
    const int w = in.width, h = in.height;
    out = image_buffer<float>(w, h, std::numeric_limits<float>::quiet_NaN());
    out_weight = image_buffer<float>(w, h, 0.0f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // mass_in is relative to the kernel's part inside the frame, so the
            // border alone never makes a coarse pixel look as if data were missing.
            double sum = 0.0, mass = 0.0, mass_in = 0.0, mass_frame = 0.0;
            for (int t = -2; t <= 2; ++t) {
                const int xx = horizontal ? x + t : x, yy = horizontal ? y : y + t;
                if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                const double kw = k[static_cast<std::size_t>(t + 2)];
                mass_frame += kw;
                const float v = in(xx, yy);
                if (!std::isfinite(v)) continue;
                sum += kw * v;
                mass += kw;
                mass_in += kw * in_weight(xx, yy);
            }
            if (mass > 0.0) {
                out(x, y) = static_cast<float>(sum / mass);
                out_weight(x, y) = static_cast<float>(mass_in / mass_frame);
            }
        }
}

} // namespace detail

/// The next coarser level of `fine`: (w + 1) / 2 x (h + 1) / 2 pixels.
inline image_buffer<float> downsample_half(image_view<const float> fine) {
    require_valid(fine, "downsample_half: image");
    image_buffer<float> in(fine.width, fine.height), weight(fine.width, fine.height, 0.0f);
    for (int y = 0; y < fine.height; ++y)
        for (int x = 0; x < fine.width; ++x) {
            in(x, y) = fine(x, y);
            weight(x, y) = std::isfinite(fine(x, y)) ? 1.0f : 0.0f;
        }
    image_buffer<float> a, aw, b, bw;
    detail::binomial_pass(in, weight, true, a, aw);
    detail::binomial_pass(a, aw, false, b, bw);
    image_buffer<float> out((fine.width + 1) / 2, (fine.height + 1) / 2,
                            std::numeric_limits<float>::quiet_NaN());
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            if (bw(2 * x, 2 * y) >= 0.5f) out(x, y) = b(2 * x, 2 * y);
    return out;
}

/// Levels 0 (the image itself) to levels - 1 (the coarsest).
inline std::vector<image_buffer<float>> build_pyramid(image_view<const float> image, int levels) {
    std::vector<image_buffer<float>> p;
    image_buffer<float> level0(image.width, image.height);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            level0(x, y) = image(x, y);
    p.push_back(std::move(level0));
    for (int l = 1; l < levels; ++l)
        p.push_back(downsample_half(p.back().view()));
    return p;
}

/// A field of the coarser level carried to a finer level of w x h pixels:
/// resampled at (x / 2, y / 2), clamped to the coarse frame, and multiplied by
/// `scale` (2 for displacements measured in pixels of their level).
inline image_buffer<float> upsample_double(image_view<const float> coarse, int w, int h,
                                           float scale) {
    image_buffer<float> out(w, h, 0.0f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            out(x, y) = scale * sample_bilinear_clamped(coarse, 0.5 * x, 0.5 * y);
    return out;
}

} // namespace dtof
