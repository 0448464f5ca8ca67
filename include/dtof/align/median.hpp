#pragma once
// The (2 r + 1)^2 median of a field, over the finite pixels of the window
// inside the frame. Applied to each flow component after every pyramid
// level: it removes isolated wrong vectors (occlusions, noise in flat areas)
// and keeps motion boundaries straight, which is why coarse-to-fine flow
// methods use it (Sun, Roth and Black, "Secrets of optical flow", 2010).
//
// The 5 x 5 median (r = 2, the flow's default) of finite fields is computed
// four pixels at a time by a comparator network: each window's columns
// sorted (shared by the windows of a row), then each rank across the five
// columns sorted; in a 5 x 5 matrix sorted along both axes six entries are
// known to lie at or below the median and six at or above, and the median is
// that of the 13 others (a pruned odd-even merge network, pads of +inf). The
// network was checked against a sort on random windows with many ties.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <utility>
#include <vector>

#include "../core/view.hpp"
#include "row_loop.hpp"

namespace dtof {

namespace detail {

/// The (2 r + 1)-wide running minimum and maximum of n values (the window
/// clipped to the row), `stride` elements apart.
inline void running_min_max(const float* in, std::ptrdiff_t stride, int n, int r, float* lo,
                            float* hi, std::ptrdiff_t out_stride) {
    for (int i = 0; i < n; ++i) {
        float a = in[i * stride], b = a;
        for (int j = std::max(0, i - r); j <= std::min(n - 1, i + r); ++j) {
            const float v = in[j * stride];
            a = v < a ? v : a;
            b = v > b ? v : b;
        }
        lo[i * out_stride] = a;
        hi[i * out_stride] = b;
    }
}

/// Comparators (low, high) on 28 slots: slot 5 i + j holds the rank-i value of
/// window column j, slots 25 to 27 are +inf; the median ends in slot 12.
inline constexpr std::uint8_t median25_network[][2] = {
    {0, 1},   {3, 4},   {2, 4},   {2, 3},   {0, 3},   {1, 4},   {1, 3},   {5, 6},   {8, 9},
    {7, 9},   {7, 8},   {5, 8},   {5, 7},   {6, 9},   {6, 8},   {6, 7},   {10, 11}, {13, 14},
    {12, 14}, {12, 13}, {10, 13}, {10, 12}, {11, 14}, {11, 13}, {11, 12}, {15, 16}, {18, 19},
    {17, 19}, {17, 18}, {15, 18}, {15, 17}, {16, 19}, {16, 18}, {16, 17}, {20, 21}, {23, 24},
    {22, 24}, {22, 23}, {20, 23}, {20, 22}, {21, 24}, {21, 23}, {21, 22}, {3, 4},   {7, 8},
    {9, 11},  {12, 13}, {15, 16}, {17, 20}, {21, 25}, {26, 27}, {3, 7},   {4, 8},   {9, 12},
    {11, 13}, {15, 17}, {16, 20}, {21, 26}, {25, 27}, {4, 7},   {11, 12}, {16, 17}, {25, 26},
    {3, 9},   {4, 11},  {7, 12},  {8, 13},  {15, 21}, {16, 25}, {17, 26}, {20, 27}, {7, 9},
    {8, 11},  {17, 21}, {20, 25}, {4, 7},   {8, 9},   {11, 12}, {16, 17}, {20, 21}, {25, 26},
    {3, 15},  {4, 16},  {7, 17},  {8, 20},  {9, 21},  {11, 25}, {12, 26}, {9, 15},  {11, 16},
    {12, 17}, {8, 11},  {12, 15}, {11, 12}};

/// The network with its slots known at compile time, so that the compiler
/// keeps the vectors in registers instead of indexing an array in memory.
template <std::size_t... K>
[[gnu::always_inline]] inline void apply_median25_network(f32x4* v, std::index_sequence<K...>) {
    auto exchange = [v](std::size_t lo, std::size_t hi) {
        const f32x4 a = v[lo], b = v[hi];
        v[lo] = min4(a, b);
        v[hi] = max4(a, b);
    };
    (exchange(median25_network[K][0], median25_network[K][1]), ...);
}

/// Sorts five vectors lane by lane (a 9-comparator network).
inline void sort5(f32x4* v) {
    constexpr int net[9][2] = {{0, 1}, {3, 4}, {2, 4}, {2, 3}, {0, 3},
                               {0, 2}, {1, 4}, {1, 3}, {1, 2}};
    for (const auto& c : net) {
        const f32x4 a = v[c[0]], b = v[c[1]];
        v[c[0]] = min4(a, b);
        v[c[1]] = max4(a, b);
    }
}

/// The 5 x 5 medians of rows 2 .. h - 3, columns 2 .. 2 + 4 k - 1 of a finite
/// field (k as many whole groups of four as fit before column w - 2);
/// returns the first column not done.
inline int median5x5_interior(image_view<const float> field, image_buffer<float>& out) {
    const int w = field.width, h = field.height;
    const int groups = (w - 4) / 4, x_end = 2 + 4 * groups;
    if (groups <= 0 || h < 5) return 2;
    // sorted columns of the current 5 rows: rank i of column x at sorted[i * w + x]
    std::vector<float> sorted(static_cast<std::size_t>(5 * w) + 4);
    const std::size_t W = static_cast<std::size_t>(w);
    for (int y = 2; y + 2 < h; ++y) {
        int x = 0;
        for (; x + 4 <= w; x += 4) {
            f32x4 v[5];
            for (int j = 0; j < 5; ++j)
                v[j] = load4(field.row(y - 2 + j) + x);
            sort5(v);
            for (int i = 0; i < 5; ++i)
                store4(sorted.data() + static_cast<std::size_t>(i) * W +
                           static_cast<std::size_t>(x),
                       v[i]);
        }
        for (; x < w; ++x) {
            float c[5];
            for (int j = 0; j < 5; ++j)
                c[j] = field(x, y - 2 + j);
            std::sort(c, c + 5);
            for (int i = 0; i < 5; ++i)
                sorted[static_cast<std::size_t>(i) * W + static_cast<std::size_t>(x)] = c[i];
        }
        for (int x0 = 2; x0 < x_end; x0 += 4) {
            f32x4 v[28];
            for (int i = 0; i < 5; ++i)
                for (int j = 0; j < 5; ++j)
                    v[5 * i + j] = load4(sorted.data() + static_cast<std::size_t>(i) * W +
                                         static_cast<std::size_t>(x0 - 2 + j));
            v[25] = v[26] = v[27] = splat4(std::numeric_limits<float>::infinity());
            apply_median25_network(v, std::make_index_sequence<std::size(median25_network)>{});
            store4(out.row(y) + x0, v[12]);
        }
    }
    return x_end;
}

} // namespace detail

/// The median of every pixel's window; where a window holds one value only
/// (a field at rest, a uniform motion) that value is taken without a sort.
namespace detail {

/// median_filtered into `out` (resized to the field's size; its storage is reused).
inline void median_filtered_into(image_view<const float> field, int radius,
                                 image_buffer<float>& out) {
    const int w = field.width, h = field.height;
    if (!out.same_size(w, h) || !out.contiguous()) out = image_buffer<float>(w, h);
    bool finite = true;
    for (int y = 0; y < h && finite; ++y)
        for (int x = 0; x < w; ++x)
            if (!std::isfinite(field(x, y))) {
                finite = false;
                break;
            }
    // window minimum and maximum (finite fields): along x, then along y
    image_buffer<float> lo, hi;
    if (finite && radius > 0 && radius != 2) {
        image_buffer<float> row_lo(w, h), row_hi(w, h);
        for (int y = 0; y < h; ++y)
            detail::running_min_max(field.row(y), 1, w, radius, row_lo.row(y), row_hi.row(y), 1);
        lo = image_buffer<float>(w, h);
        hi = image_buffer<float>(w, h);
        std::vector<float> a(static_cast<std::size_t>(h)), b(a.size());
        for (int x = 0; x < w; ++x) {
            detail::running_min_max(row_lo.data() + x, w, h, radius, a.data(), b.data(), 1);
            for (int y = 0; y < h; ++y)
                lo(x, y) = a[static_cast<std::size_t>(y)];
            detail::running_min_max(row_hi.data() + x, w, h, radius, a.data(), b.data(), 1);
            for (int y = 0; y < h; ++y)
                hi(x, y) = b[static_cast<std::size_t>(y)];
        }
    }
    // the interior by the network, the rest window by window
    const int done_to = finite && radius == 2 ? detail::median5x5_interior(field, out) : 2;
    std::vector<float> window;
    window.reserve(static_cast<std::size_t>((2 * radius + 1) * (2 * radius + 1)));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (y >= 2 && y + 2 < h && x >= 2 && x < done_to) continue;
            if (!lo.empty() && lo(x, y) == hi(x, y)) {
                out(x, y) = lo(x, y);
                continue;
            }
            window.clear();
            for (int j = std::max(0, y - radius); j <= std::min(h - 1, y + radius); ++j)
                for (int i = std::max(0, x - radius); i <= std::min(w - 1, x + radius); ++i)
                    if (std::isfinite(field(i, j))) window.push_back(field(i, j));
            if (window.empty()) {
                out(x, y) = field(x, y);
                continue;
            }
            auto mid = window.begin() + static_cast<std::ptrdiff_t>(window.size() / 2);
            std::nth_element(window.begin(), mid, window.end());
            out(x, y) = *mid;
        }
}

} // namespace detail

inline image_buffer<float> median_filtered(image_view<const float> field, int radius) {
    require_valid(field, "median_filtered: field");
    image_buffer<float> out;
    detail::median_filtered_into(field, radius, out);
    return out;
}

} // namespace dtof
