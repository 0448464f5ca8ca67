#pragma once
// Bilinear sampling of an image at a real-valued position, with a strict
// notion of "no data": a position outside the frame (see sample_border), or
// one whose interpolation would use a non-finite pixel with a non-zero
// weight, gives NaN. A neighbour with zero weight is never read, so a pixel
// is never invented from the border or from an invalid neighbour.
#include <cmath>
#include <limits>

#include "view.hpp"

namespace dtof {

/// Where a sampled position still has data.
enum class sample_border {
    /// The pixels' footprints, [-1/2, w - 1/2] x [-1/2, h - 1/2]: within the
    /// outer half pixel the border pixel's own value is used (alignment).
    footprint,
    /// The pixel centres, [0, w - 1] x [0, h - 1], with 1e-9 pixel of slack
    /// so that rounding of an inverse map does not lose the border row
    /// (registration of a second sensor: nothing is extrapolated).
    centres,
};

/// image(x, y) interpolated bilinearly; NaN where there is no source (see above).
inline float sample_bilinear(image_view<const float> image, double x, double y,
                             sample_border border = sample_border::footprint) {
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    const double margin = border == sample_border::footprint ? 0.5 : 1e-9;
    if (!(x >= -margin) || !(y >= -margin) || x > image.width - 1.0 + margin ||
        y > image.height - 1.0 + margin)
        return nan;
    x = std::fmin(std::fmax(x, 0.0), image.width - 1.0);
    y = std::fmin(std::fmax(y, 0.0), image.height - 1.0);
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const double fx = x - x0, fy = y - y0;
    // a position on the last row or column stays inside the frame
    const int x1 = fx > 0.0 ? x0 + 1 : x0, y1 = fy > 0.0 ? y0 + 1 : y0;
    const double v00 = image(x0, y0), v10 = image(x1, y0), v01 = image(x0, y1), v11 = image(x1, y1);
    const double top = fx > 0.0 ? (1.0 - fx) * v00 + fx * v10 : v00;
    const double bottom = fx > 0.0 ? (1.0 - fx) * v01 + fx * v11 : v01;
    const double v = fy > 0.0 ? (1.0 - fy) * top + fy * bottom : top;
    return std::isfinite(v) ? static_cast<float>(v) : nan;
}

} // namespace dtof
