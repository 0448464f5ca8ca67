#pragma once
// A dense displacement field between two images of the same size: the point
// of the reference image at pixel (x, y) is seen in the other image at
// (x + dx(x, y), y + dy(x, y)). Units: pixels of displacement, for one pair of
// subframes (not per second). Pixel centres are at integer coordinates.
#include <cmath>
#include <cstddef>

#include "../core/view.hpp"

namespace dtof {

struct flow_field {
    image_buffer<float> dx; ///< horizontal displacement [pixels], + to the right (column x)
    image_buffer<float> dy; ///< vertical displacement [pixels], + downwards (row y)

    flow_field() = default;
    /// A zero field of w x h pixels.
    flow_field(int w, int h) : dx(w, h, 0.0f), dy(w, h, 0.0f) {}

    int width() const { return dx.width; }
    int height() const { return dx.height; }
    /// |displacement| at (x, y) [pixels].
    double magnitude(int x, int y) const {
        return std::hypot(static_cast<double>(dx(x, y)), static_cast<double>(dy(x, y)));
    }
};

} // namespace dtof
