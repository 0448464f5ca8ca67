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

/// The next coarser level of `fine`: (w + 1) / 2 x (h + 1) / 2 pixels. The
/// two passes of binomial smoothing, evaluated only where the coarse level keeps
/// them (even columns along x, then even rows along y): the same values.
inline image_buffer<float> downsample_half(image_view<const float> fine) {
    require_valid(fine, "downsample_half: image");
    static constexpr std::array<double, 5> k{1.0 / 16, 4.0 / 16, 6.0 / 16, 4.0 / 16, 1.0 / 16};
    const int w = fine.width, h = fine.height, cw = (w + 1) / 2, ch = (h + 1) / 2;
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    // along x at the even columns of every row: value (NaN: none) and weight
    image_buffer<float> a(cw, h, nan), aw(cw, h, 0.0f);
    for (int y = 0; y < h; ++y) {
        const float* row = fine.row(y);
        for (int X = 0; X < cw; ++X) {
            const int x = 2 * X;
            double sum = 0.0, mass = 0.0, mass_in = 0.0, mass_frame = 0.0;
            for (int t = -2; t <= 2; ++t) {
                const int xx = x + t;
                if (xx < 0 || xx >= w) continue;
                const double kw = k[static_cast<std::size_t>(t + 2)];
                mass_frame += kw;
                const float v = row[xx];
                if (!std::isfinite(v)) continue;
                sum += kw * v;
                mass += kw;
                mass_in += kw; // the input's weight is 1 where it has data
            }
            if (mass > 0.0) {
                a(X, y) = static_cast<float>(static_cast<float>(sum / mass));
                aw(X, y) = static_cast<float>(mass_in / mass_frame);
            }
        }
    }
    // along y at the even rows
    image_buffer<float> out(cw, ch, nan);
    for (int Y = 0; Y < ch; ++Y) {
        const int y = 2 * Y;
        for (int X = 0; X < cw; ++X) {
            double sum = 0.0, mass = 0.0, mass_in = 0.0, mass_frame = 0.0;
            for (int t = -2; t <= 2; ++t) {
                const int yy = y + t;
                if (yy < 0 || yy >= h) continue;
                const double kw = k[static_cast<std::size_t>(t + 2)];
                mass_frame += kw;
                const float v = a(X, yy);
                if (!std::isfinite(v)) continue;
                sum += kw * v;
                mass += kw;
                mass_in += kw * aw(X, yy);
            }
            if (mass > 0.0 && static_cast<float>(mass_in / mass_frame) >= 0.5f)
                out(X, Y) = static_cast<float>(sum / mass);
        }
    }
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
