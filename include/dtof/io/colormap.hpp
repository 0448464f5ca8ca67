#pragma once
// Colour maps for the result images, and robust display limits.
//  - sequential: viridis (perceptually uniform, readable in grey and by
//    colour-blind viewers) for depth and amplitude;
//  - diverging: blue - near-white - red (ColorBrewer RdBu, reversed) for
//    velocity, with zero at the neutral middle when the limits are symmetric:
//    blue moves away from the camera, red towards it (model.md's sign).
// NaN (an invalid pixel) is drawn in a mid grey that neither map contains.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace dtof::io {

struct rgb8 {
    std::uint8_t r = 0, g = 0, b = 0;
    friend bool operator==(const rgb8&, const rgb8&) = default;
};

enum class colormap {
    viridis,           ///< sequential, for depth and amplitude
    diverging_blue_red ///< diverging, for signed velocity
};

/// The colour of an invalid (NaN) pixel.
inline constexpr rgb8 nan_colour{128, 128, 128};

namespace detail {

// matplotlib's viridis (Stefan van der Walt, Nathaniel Smith, Eric Firing;
// CC0 public domain), 256 entries rounded to 8 bits, as 0xRRGGBB.
inline constexpr std::array<std::uint32_t, 256> viridis_table{
    0x440154, 0x440256, 0x450457, 0x450559, 0x46075a, 0x46085c, 0x460a5d, 0x460b5e, 0x470d60,
    0x470e61, 0x471063, 0x471164, 0x471365, 0x481467, 0x481668, 0x481769, 0x48186a, 0x481a6c,
    0x481b6d, 0x481c6e, 0x481d6f, 0x481f70, 0x482071, 0x482173, 0x482374, 0x482475, 0x482576,
    0x482677, 0x482878, 0x482979, 0x472a7a, 0x472c7a, 0x472d7b, 0x472e7c, 0x472f7d, 0x46307e,
    0x46327e, 0x46337f, 0x463480, 0x453581, 0x453781, 0x453882, 0x443983, 0x443a83, 0x443b84,
    0x433d84, 0x433e85, 0x423f85, 0x424086, 0x424186, 0x414287, 0x414487, 0x404588, 0x404688,
    0x3f4788, 0x3f4889, 0x3e4989, 0x3e4a89, 0x3e4c8a, 0x3d4d8a, 0x3d4e8a, 0x3c4f8a, 0x3c508b,
    0x3b518b, 0x3b528b, 0x3a538b, 0x3a548c, 0x39558c, 0x39568c, 0x38588c, 0x38598c, 0x375a8c,
    0x375b8d, 0x365c8d, 0x365d8d, 0x355e8d, 0x355f8d, 0x34608d, 0x34618d, 0x33628d, 0x33638d,
    0x32648e, 0x32658e, 0x31668e, 0x31678e, 0x31688e, 0x30698e, 0x306a8e, 0x2f6b8e, 0x2f6c8e,
    0x2e6d8e, 0x2e6e8e, 0x2e6f8e, 0x2d708e, 0x2d718e, 0x2c718e, 0x2c728e, 0x2c738e, 0x2b748e,
    0x2b758e, 0x2a768e, 0x2a778e, 0x2a788e, 0x29798e, 0x297a8e, 0x297b8e, 0x287c8e, 0x287d8e,
    0x277e8e, 0x277f8e, 0x27808e, 0x26818e, 0x26828e, 0x26828e, 0x25838e, 0x25848e, 0x25858e,
    0x24868e, 0x24878e, 0x23888e, 0x23898e, 0x238a8d, 0x228b8d, 0x228c8d, 0x228d8d, 0x218e8d,
    0x218f8d, 0x21908d, 0x21918c, 0x20928c, 0x20928c, 0x20938c, 0x1f948c, 0x1f958b, 0x1f968b,
    0x1f978b, 0x1f988b, 0x1f998a, 0x1f9a8a, 0x1e9b8a, 0x1e9c89, 0x1e9d89, 0x1f9e89, 0x1f9f88,
    0x1fa088, 0x1fa188, 0x1fa187, 0x1fa287, 0x20a386, 0x20a486, 0x21a585, 0x21a685, 0x22a785,
    0x22a884, 0x23a983, 0x24aa83, 0x25ab82, 0x25ac82, 0x26ad81, 0x27ad81, 0x28ae80, 0x29af7f,
    0x2ab07f, 0x2cb17e, 0x2db27d, 0x2eb37c, 0x2fb47c, 0x31b57b, 0x32b67a, 0x34b679, 0x35b779,
    0x37b878, 0x38b977, 0x3aba76, 0x3bbb75, 0x3dbc74, 0x3fbc73, 0x40bd72, 0x42be71, 0x44bf70,
    0x46c06f, 0x48c16e, 0x4ac16d, 0x4cc26c, 0x4ec36b, 0x50c46a, 0x52c569, 0x54c568, 0x56c667,
    0x58c765, 0x5ac864, 0x5cc863, 0x5ec962, 0x60ca60, 0x63cb5f, 0x65cb5e, 0x67cc5c, 0x69cd5b,
    0x6ccd5a, 0x6ece58, 0x70cf57, 0x73d056, 0x75d054, 0x77d153, 0x7ad151, 0x7cd250, 0x7fd34e,
    0x81d34d, 0x84d44b, 0x86d549, 0x89d548, 0x8bd646, 0x8ed645, 0x90d743, 0x93d741, 0x95d840,
    0x98d83e, 0x9bd93c, 0x9dd93b, 0xa0da39, 0xa2da37, 0xa5db36, 0xa8db34, 0xaadc32, 0xaddc30,
    0xb0dd2f, 0xb2dd2d, 0xb5de2b, 0xb8de29, 0xbade28, 0xbddf26, 0xc0df25, 0xc2df23, 0xc5e021,
    0xc8e020, 0xcae11f, 0xcde11d, 0xd0e11c, 0xd2e21b, 0xd5e21a, 0xd8e219, 0xdae319, 0xdde318,
    0xdfe318, 0xe2e418, 0xe5e419, 0xe7e419, 0xeae51a, 0xece51b, 0xefe51c, 0xf1e51d, 0xf4e61e,
    0xf6e620, 0xf8e621, 0xfbe723, 0xfde725,
};

// ColorBrewer RdBu (11 classes), reversed so that negative is blue.
inline constexpr std::array<std::uint32_t, 11> blue_red_table{
    0x053061, 0x2166ac, 0x4393c3, 0x92c5de, 0xd1e5f0, 0xf7f7f7,
    0xfddbc7, 0xf4a582, 0xd6604d, 0xb2182b, 0x67001f,
};

/// std::lround for 0 <= v < 2^31, without the library call: v - trunc(v) is
/// exact, so comparing it with one half rounds halves up as lround does.
inline std::uint32_t round_nonnegative(double v) {
    const auto i = static_cast<std::uint32_t>(v);
    return i + (v - static_cast<double>(i) >= 0.5 ? 1u : 0u);
}

/// Linear interpolation in a table of `n` >= 2 colours at t in [0, 1].
inline rgb8 lerp_table(const std::uint32_t* table, std::size_t n, double t) {
    const double x = t * static_cast<double>(n - 1);
    const std::size_t i = std::min(static_cast<std::size_t>(x), n - 2);
    const double f = x - static_cast<double>(i);
    auto channel = [&](int shift) {
        const double a = static_cast<double>((table[i] >> shift) & 0xff);
        const double b = static_cast<double>((table[i + 1] >> shift) & 0xff);
        return static_cast<std::uint8_t>(round_nonnegative(a + (b - a) * f));
    };
    return {channel(16), channel(8), channel(0)};
}

template <std::size_t N>
rgb8 lerp_table(const std::array<std::uint32_t, N>& table, double t) {
    return lerp_table(table.data(), N, t);
}

/// The colours of a map.
inline std::span<const std::uint32_t> table_of(colormap map) {
    switch (map) {
    case colormap::viridis:
        return viridis_table;
    case colormap::diverging_blue_red:
        return blue_red_table;
    }
    return {};
}

} // namespace detail

/// The colour at position t in [0, 1] (clamped) of a map.
inline rgb8 colour_at(colormap map, double t) {
    t = std::clamp(t, 0.0, 1.0);
    const auto table = detail::table_of(map);
    if (table.size() < 2) return nan_colour;
    return detail::lerp_table(table.data(), table.size(), t);
}

/// The colour of value v with display limits [lo, hi]: values outside clamp to
/// the ends (so +-inf are the end colours), NaN is nan_colour.
inline rgb8 colour_of(colormap map, double v, double lo, double hi) {
    if (std::isnan(v)) return nan_colour;
    if (!(hi > lo)) return colour_at(map, 0.5);
    return colour_at(map, (v - lo) / (hi - lo));
}

namespace detail {

/// colour_of for a row of values, written as RGB bytes, each value repeated
/// `repeat` times across (the upscaling): the same colours, with the map's
/// table looked up once per row instead of once per value.
inline void colour_row(colormap map, const float* values, std::size_t count, double lo, double hi,
                       int repeat, std::uint8_t* out) {
    const auto table = table_of(map);
    for (std::size_t x = 0; x < count; ++x) {
        const double v = values[x];
        rgb8 c;
        if (std::isnan(v))
            c = nan_colour;
        else if (!(hi > lo) || table.size() < 2)
            c = colour_at(map, 0.5);
        else
            c = lerp_table(table.data(), table.size(), std::clamp((v - lo) / (hi - lo), 0.0, 1.0));
        for (int k = 0; k < repeat; ++k) {
            out[0] = c.r;
            out[1] = c.g;
            out[2] = c.b;
            out += 3;
        }
    }
}

} // namespace detail

/// Display limits [lo, hi] of a map.
struct display_range {
    double lo = 0.0;
    double hi = 1.0;
};

/// How auto_range chooses limits from the data.
enum class range_kind {
    percentile, ///< [p, 100 - p] percentiles, for depth
    from_zero,  ///< [0, 100 - p percentile], for amplitude
    symmetric   ///< [-m, m], m the 100 - p percentile of |v|: zero in the middle, for velocity
};

/// Robust display limits: the `clip_percent` tails of the finite values are
/// ignored so that a few outliers do not wash out the image. Always returns
/// finite limits with lo < hi (no finite data gives [0, 1], or [-1, 1] symmetric).
inline display_range auto_range(std::span<const float> values, range_kind kind,
                                double clip_percent = 1.0) {
    // The finite values as float (|v| for symmetric): exact, and half the
    // bytes to partition of double.
    std::vector<float> v(values.size());
    std::size_t finite = 0;
    for (float x : values)
        if (std::isfinite(x)) v[finite++] = kind == range_kind::symmetric ? std::fabs(x) : x;
    v.resize(finite);
    const double p = std::clamp(clip_percent, 0.0, 49.0) / 100.0;
    // Nearest-rank percentile on the sorted values. A later, lower rank
    // partitions only the part below the rank before it, which holds the
    // smallest values already (nth_element's guarantee).
    std::size_t partitioned = v.size();
    auto percentile = [&](double q) {
        const std::size_t k =
            static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
        const auto end =
            v.begin() + static_cast<std::ptrdiff_t>(k < partitioned ? partitioned : v.size());
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), end);
        partitioned = k;
        return static_cast<double>(v[k]);
    };
    display_range r;
    if (v.empty()) return kind == range_kind::symmetric ? display_range{-1.0, 1.0} : r;
    switch (kind) {
    case range_kind::percentile: {
        const double hi = percentile(1.0 - p);
        const double lo = percentile(p);
        r = {lo, hi};
        break;
    }
    case range_kind::from_zero:
        r = {0.0, percentile(1.0 - p)};
        break;
    case range_kind::symmetric: {
        const double m = percentile(1.0 - p);
        r = {-m, m};
        break;
    }
    }
    if (!(r.hi > r.lo)) {
        // Constant data: a unit-wide window around it (or +-1 around zero).
        const double c = kind == range_kind::symmetric ? 0.0 : r.lo;
        const double half = c == 0.0 ? 1.0 : 0.5 * std::fabs(c);
        r = kind == range_kind::from_zero && c == 0.0 ? display_range{0.0, 1.0}
                                                      : display_range{c - half, c + half};
    }
    return r;
}

} // namespace dtof::io
