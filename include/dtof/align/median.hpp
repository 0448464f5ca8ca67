#pragma once
// The (2 r + 1)^2 median of a field, over the finite pixels of the window
// inside the frame. Applied to each flow component after every pyramid
// level: it removes isolated wrong vectors (occlusions, noise in flat areas)
// and keeps motion boundaries straight, which is why coarse-to-fine flow
// methods use it (Sun, Roth and Black, "Secrets of optical flow", 2010).
#include <algorithm>
#include <cmath>
#include <vector>

#include "../core/view.hpp"

namespace dtof {

inline image_buffer<float> median_filtered(image_view<const float> field, int radius) {
    require_valid(field, "median_filtered: field");
    image_buffer<float> out(field.width, field.height);
    std::vector<float> window;
    window.reserve(static_cast<std::size_t>((2 * radius + 1) * (2 * radius + 1)));
    for (int y = 0; y < field.height; ++y)
        for (int x = 0; x < field.width; ++x) {
            window.clear();
            for (int j = std::max(0, y - radius); j <= std::min(field.height - 1, y + radius); ++j)
                for (int i = std::max(0, x - radius); i <= std::min(field.width - 1, x + radius);
                     ++i)
                    if (std::isfinite(field(i, j))) window.push_back(field(i, j));
            if (window.empty()) {
                out(x, y) = field(x, y);
                continue;
            }
            auto mid = window.begin() + static_cast<std::ptrdiff_t>(window.size() / 2);
            std::nth_element(window.begin(), mid, window.end());
            out(x, y) = *mid;
        }
    return out;
}

} // namespace dtof
