#pragma once
// Interpolation for the alignment stage: bicubic inside the flow, bilinear
// (core/sample.hpp) for warps, and a clamped variant for smooth fields.
#include <cmath>
#include <cstring>
#include <limits>

#include "../core/sample.hpp"

namespace dtof {

namespace detail {
/// The Catmull-Rom (a = -1/2) weights of the four samples around fraction t.
inline void catmull_rom_weights(double t, double* w) {
    const double t2 = t * t, t3 = t2 * t;
    w[0] = -0.5 * t3 + t2 - 0.5 * t;
    w[1] = 1.5 * t3 - 2.5 * t2 + 1.0;
    w[2] = -1.5 * t3 + 2.0 * t2 + 0.5 * t;
    w[3] = 0.5 * t3 - 0.5 * t2;
}
} // namespace detail

/// Catmull-Rom (Keys, a = -1/2) bicubic interpolation where the 4 x 4
/// neighbourhood is inside the frame and finite, bilinear otherwise (same
/// no-data rule). Used inside the flow: bilinear interpolation shifts the
/// phase of fine texture by up to a tenth of a pixel at fractional
/// positions, which biases a flow that matches warped against reference;
/// the cubic kernel reproduces quadratics exactly and leaves a small fraction of that.
inline float sample_cubic(image_view<const float> image, double x, double y) {
    const double fx0 = std::floor(x), fy0 = std::floor(y);
    if (!(fx0 >= 1.0) || !(fy0 >= 1.0) || fx0 + 2 > image.width - 1 || fy0 + 2 > image.height - 1)
        return sample_bilinear(image, x, y);
    const int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0);
    double wx[4], wy[4];
    detail::catmull_rom_weights(x - fx0, wx);
    detail::catmull_rom_weights(y - fy0, wy);
    double v = 0.0;
    for (int j = 0; j < 4; ++j) {
        double row = 0.0;
        for (int i = 0; i < 4; ++i)
            row += wx[i] * image(x0 - 1 + i, y0 - 1 + j);
        v += wy[j] * row;
    }
    if (!std::isfinite(v)) return sample_bilinear(image, x, y);
    return static_cast<float>(v);
}

namespace detail {

/// sample_cubic(image, x, y) in single precision, four taps at a time: the
/// value of the flow's warps, to within the rounding of floats (a few 1e-7
/// of the image's range); the cases near the border or next to no data are
/// sample_cubic's.
[[gnu::always_inline]] inline float sample_cubic_float(image_view<const float> image, float x,
                                                       float y) {
    if (!(x >= 1.0f) || !(y >= 1.0f) || !(x < static_cast<float>(image.width)) ||
        !(y < static_cast<float>(image.height)))
        return sample_cubic(image, x, y);
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y); // floor: x, y >= 1
    if (x0 + 2 > image.width - 1 || y0 + 2 > image.height - 1) return sample_cubic(image, x, y);
    using v4 = float __attribute__((vector_size(16)));
    auto weights = [](float t) {
        const float t2 = t * t, t3 = t2 * t;
        return v4{-0.5f * t3 + t2 - 0.5f * t, 1.5f * t3 - 2.5f * t2 + 1.0f,
                  -1.5f * t3 + 2.0f * t2 + 0.5f * t, 0.5f * t3 - 0.5f * t2};
    };
    const v4 wx = weights(x - static_cast<float>(x0)), wy = weights(y - static_cast<float>(y0));
    auto row = [&](int j) {
        v4 r;
        std::memcpy(&r, image.row(y0 - 1 + j) + (x0 - 1), sizeof r);
        return r;
    };
    const v4 c = wy[0] * row(0) + wy[1] * row(1) + wy[2] * row(2) + wy[3] * row(3);
    const v4 p = c * wx;
    const float v = (p[0] + p[1]) + (p[2] + p[3]);
    if (!std::isfinite(v)) return sample_bilinear(image, x, y);
    return v;
}

/// sample_bilinear(image, x, y) (footprint border), the same value, with the
/// common case (a position inside the grid of pixel centres) found without
/// the calls to fmin and fmax.
inline float sample_bilinear_inside(image_view<const float> image, double x, double y) {
    if (!(x >= 0.0) || !(y >= 0.0) || !(x < image.width - 1.0) || !(y < image.height - 1.0))
        return sample_bilinear(image, x, y);
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const double fx = x - x0, fy = y - y0;
    const float* r0 = image.row(y0) + x0;
    const double v00 = r0[0];
    const double top = fx > 0.0 ? (1.0 - fx) * v00 + fx * static_cast<double>(r0[1]) : v00;
    double v = top;
    if (fy > 0.0) {
        const float* r1 = image.row(y0 + 1) + x0;
        const double v01 = r1[0];
        const double bottom = fx > 0.0 ? (1.0 - fx) * v01 + fx * static_cast<double>(r1[1]) : v01;
        v = (1.0 - fy) * top + fy * bottom;
    }
    return std::isfinite(v) ? static_cast<float>(v) : std::numeric_limits<float>::quiet_NaN();
}

} // namespace detail

/// Like sample_bilinear, but a position outside the frame is clamped onto it
/// (for smooth fields such as a flow being upsampled, never for measurements).
inline float sample_bilinear_clamped(image_view<const float> image, double x, double y) {
    const double cx = x > 0.0 ? (x < image.width - 1.0 ? x : image.width - 1.0) : 0.0;
    const double cy = y > 0.0 ? (y < image.height - 1.0 ? y : image.height - 1.0) : 0.0;
    if (!std::isnan(x) && !std::isnan(y)) return detail::sample_bilinear_inside(image, cx, cy);
    return sample_bilinear(image, std::fmin(std::fmax(x, 0.0), image.width - 1.0),
                           std::fmin(std::fmax(y, 0.0), image.height - 1.0));
}

} // namespace dtof
