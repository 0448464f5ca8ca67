#pragma once
// A demultiplexed subframe as the reconstruction holds it: its values (a raw
// plane read in place while nothing writes to it), valid flags, the layout's
// noise scale and its saturation flags; and how each is made from a capture's
// planes through the layout.
#include <cstdint>
#include <cstring>
#include <vector>

#include "../core/capture.hpp"
#include "../core/view.hpp"
#include "../layout/any_layout.hpp"

namespace dtof::detail {

/// A bucket this close to the full well (relative) counts as saturated.
inline constexpr double saturation_margin = 2e-3;

/// flag[i] = the fuller bucket (sum + |diff|) / 2 of sample i is at or above `limit`
/// (NaN: not flagged); exact in float, and a loop the compiler vectorises.
inline void flag_at_or_above(std::uint8_t* __restrict flag, const float* __restrict sum,
                             const float* __restrict diff, std::size_t n, float limit) {
    for (std::size_t i = 0; i < n; ++i) {
        std::uint32_t bits;
        std::memcpy(&bits, diff + i, sizeof bits);
        bits &= 0x7fffffffu; // |diff|
        float magnitude;
        std::memcpy(&magnitude, &bits, sizeof bits);
        flag[i] = static_cast<std::uint8_t>(0.5f * (sum[i] + magnitude) >= limit);
    }
}

/// A subframe's values: a raw plane read in place (a layout's identity
/// plane, no copy) until something writes to it, then a copy of its own.
struct subframe_values {
    image_buffer<float> owned;
    image_view<const float> borrowed;

    bool empty() const { return owned.empty() && borrowed.empty(); }
    bool in_place() const { return owned.empty() && !borrowed.empty(); }
    std::size_t size() const {
        return in_place() ? static_cast<std::size_t>(borrowed.width) * borrowed.height
                          : owned.pixels.size();
    }
    /// Pixel i of the dense width x height frame.
    float operator[](std::size_t i) const {
        return in_place() ? borrowed.data[i] : owned.pixels[i];
    }
    image_view<const float> view() const { return in_place() ? borrowed : owned.view(); }
    /// The values to write to: the plane is copied the first time.
    image_buffer<float>& own() {
        if (in_place()) {
            owned = image_buffer<float>(borrowed.width, borrowed.height);
            for (int y = 0; y < borrowed.height; ++y)
                for (int x = 0; x < borrowed.width; ++x)
                    owned(x, y) = borrowed(x, y);
            borrowed = {};
        }
        return owned;
    }
    std::vector<float> to_vector() const {
        std::vector<float> v(size());
        for (std::size_t i = 0; i < v.size(); ++i)
            v[i] = (*this)[i];
        return v;
    }
};

/// One demultiplexed subframe: values [electrons], valid flags, and the
/// layout's noise variance scale (1 where measured, below where interpolated).
struct subframe_image {
    subframe_values value;
    image_buffer<std::uint8_t> valid;
    image_buffer<float> scale; ///< empty: 1 wherever valid
    /// Demultiplexed flags (saturation) as 0/1 bytes, until flags_as_values() turns them into
    /// values (what alignment warps and the fit reads).
    image_buffer<std::uint8_t> flags;
    bool empty() const { return value.empty(); }
};

/// flag[x] = std::isfinite(v[x]): the exponent bits not all set, a loop the compiler vectorises.
inline void finite_flags(std::uint8_t* __restrict flag, const float* __restrict v, int n) {
    for (int x = 0; x < n; ++x) {
        std::uint32_t bits;
        std::memcpy(&bits, v + x, sizeof bits);
        flag[x] = (bits & 0x7f800000u) != 0x7f800000u ? 1 : 0;
    }
}

inline subframe_image demultiplexed(const any_layout& layout, const capture_meta& meta,
                                    const raw_planes& raw, int subframe, bool with_scale) {
    subframe_image img;
    const int w = meta.width, h = meta.height;
    img.valid = image_buffer<std::uint8_t>(w, h, 0);
    const int p = layout.identity_plane(meta, subframe);
    if (p >= 0 && p < raw.planes && raw.width == w && raw.height == h) {
        // the raw plane is the subframe's image: read it where it is
        img.value.borrowed = raw.view(p);
        for (int y = 0; y < h; ++y)
            finite_flags(img.valid.row(y), img.value.borrowed.row(y), w);
        return img;
    }
    img.value.owned = image_buffer<float>(w, h, 0.0f);
    if (with_scale) img.scale = image_buffer<float>(w, h, 1.0f);
    if (with_scale)
        layout.demultiplex(meta, raw, subframe, img.value.owned.view(), img.valid.view(),
                           img.scale.view());
    else
        layout.demultiplex(meta, raw, subframe, img.value.owned.view(), img.valid.view());
    return img;
}

/// A subframe's saturation flags demultiplexed as flags (the layout's
/// demultiplex_mask), as bytes in `flags`; flags_as_values() makes them values.
inline subframe_image demultiplexed_flags(const any_layout& layout, const capture_meta& meta,
                                          const plane_stack<std::uint8_t>& flags, int subframe) {
    subframe_image img;
    img.flags = image_buffer<std::uint8_t>(meta.width, meta.height, 0);
    layout.demultiplex_mask(meta, flags, subframe, img.flags.view());
    return img;
}

/// The flags held as 0/1 values (all valid), so that alignment warps them like the
/// readings; a warped value is flagged if it is not 0.
inline void flags_as_values(subframe_image& img) {
    if (img.flags.empty()) return;
    const int w = img.flags.width, h = img.flags.height;
    img.value.owned = image_buffer<float>(w, h, 0.0f);
    img.valid = image_buffer<std::uint8_t>(w, h, 1);
    for (std::size_t i = 0; i < img.flags.pixels.size(); ++i)
        img.value.owned.pixels[i] = img.flags.pixels[i] ? 1.0f : 0.0f;
    img.flags = {};
}

} // namespace dtof::detail
