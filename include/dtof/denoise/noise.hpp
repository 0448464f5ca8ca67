#pragma once
// Robust noise level of a map (velocity or depth) from the data alone: the
// median absolute response to the 3 x 3 kernel
//     [1 -2 1; -2 4 -2; 1 -2 1] = (1, -2, 1) x (1, -2, 1),
// which cancels any field linear in x or in y (planes, a rotating target's
// velocity ramp), so what remains is noise plus sparse edge responses that
// the median ignores. For noise of std sigma_i = sigma / sqrt(w_i) the
// response has std sigma sqrt(sum_i k_i^2 / w_i); dividing by that factor makes
// every response a sample of N(0, sigma^2), and sigma = 1.4826 median |z|
// (1.4826 = 1 / Phi^-1(3/4), the MAD of a standard normal).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "../core/view.hpp"

namespace dtof {

namespace detail {

/// sigma at unit weight; `weight` row-major w x h, 0 marks unusable pixels.
/// Returns 0 when no 3 x 3 neighbourhood is complete.
template <class Weight>
double noise_sigma_of(image_view<const float> map, const std::vector<Weight>& weight) {
    static constexpr double k[3] = {1.0, -2.0, 1.0};
    const int w = map.width, h = map.height;
    std::vector<double> z;
    z.reserve(map.pixel_count());
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            double response = 0.0, variance = 0.0;
            bool complete = true;
            for (int j = -1; j <= 1 && complete; ++j)
                for (int i = -1; i <= 1; ++i) {
                    const double wi =
                        weight[static_cast<std::size_t>(y + j) * static_cast<std::size_t>(w) +
                               static_cast<std::size_t>(x + i)];
                    if (!(wi > 0)) {
                        complete = false;
                        break;
                    }
                    const double kij = k[i + 1] * k[j + 1];
                    response += kij * map(x + i, y + j);
                    variance += kij * kij / wi;
                }
            if (complete) z.push_back(std::fabs(response) / std::sqrt(variance));
        }
    if (z.empty()) return 0.0;
    auto mid = z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2);
    std::nth_element(z.begin(), mid, z.end());
    return 1.4826 * *mid;
}

} // namespace detail

/// Noise std of a map with uniform noise, estimated from the map; NaN pixels
/// are skipped. 0 when the map is noise-free or smaller than 3 x 3.
inline double estimate_noise_sigma(image_view<const float> map) {
    require_valid(map, "estimate_noise_sigma: map");
    std::vector<double> weight(map.pixel_count());
    for (int y = 0; y < map.height; ++y)
        for (int x = 0; x < map.width; ++x)
            weight[static_cast<std::size_t>(y) * static_cast<std::size_t>(map.width) +
                   static_cast<std::size_t>(x)] = std::isfinite(map(x, y)) ? 1.0 : 0.0;
    return detail::noise_sigma_of(map, weight);
}

} // namespace dtof
