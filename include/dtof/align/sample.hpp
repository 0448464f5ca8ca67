#pragma once
// Bilinear sampling of an image at a real-valued position, with a strict
// notion of "no data": a position outside the frame's pixels' footprints,
// [-1/2, w - 1/2] x [-1/2, h - 1/2], or one whose interpolation would use a
// non-finite pixel with a non-zero weight, gives NaN. Within the outer half
// pixel the border pixel's value is used (its own footprint); beyond it, a
// pixel is never invented from the border or from an invalid neighbour.
#include <cmath>
#include <limits>

#include "../core/view.hpp"

namespace dtof {

/// image(x, y) interpolated bilinearly; NaN where there is no source (see above).
inline float sample_bilinear(image_view<const float> image, double x, double y) {
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    if (!(x >= -0.5) || !(y >= -0.5) || x > image.width - 0.5 || y > image.height - 0.5) return nan;
    x = std::fmin(std::fmax(x, 0.0), image.width - 1.0);
    y = std::fmin(std::fmax(y, 0.0), image.height - 1.0);
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const double fx = x - x0, fy = y - y0;
    // a neighbour with zero weight is not read: a position on the last row or
    // column stays inside the frame
    const int x1 = fx > 0.0 ? x0 + 1 : x0, y1 = fy > 0.0 ? y0 + 1 : y0;
    const double v00 = image(x0, y0), v10 = image(x1, y0), v01 = image(x0, y1), v11 = image(x1, y1);
    const double top = fx > 0.0 ? (1.0 - fx) * v00 + fx * v10 : v00;
    const double bottom = fx > 0.0 ? (1.0 - fx) * v01 + fx * v11 : v01;
    const double v = fy > 0.0 ? (1.0 - fy) * top + fy * bottom : top;
    return std::isfinite(v) ? static_cast<float>(v) : nan;
}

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
    auto weights = [](double t, double* w) {
        const double t2 = t * t, t3 = t2 * t;
        w[0] = -0.5 * t3 + t2 - 0.5 * t;
        w[1] = 1.5 * t3 - 2.5 * t2 + 1.0;
        w[2] = -1.5 * t3 + 2.0 * t2 + 0.5 * t;
        w[3] = 0.5 * t3 - 0.5 * t2;
    };
    double wx[4], wy[4];
    weights(x - fx0, wx);
    weights(y - fy0, wy);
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

/// Like sample_bilinear, but a position outside the frame is clamped onto it
/// (for smooth fields such as a flow being upsampled, never for measurements).
inline float sample_bilinear_clamped(image_view<const float> image, double x, double y) {
    return sample_bilinear(image, std::fmin(std::fmax(x, 0.0), image.width - 1.0),
                           std::fmin(std::fmax(y, 0.0), image.height - 1.0));
}

} // namespace dtof
