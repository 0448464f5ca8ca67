#pragma once
// Every subframe of a capture demultiplexed onto the sensor-0 grid, with one
// validity mask for the pixels every subframe could be recovered at.
#include <cstdint>
#include <vector>

#include "../core/view.hpp"
#include "concept.hpp"

namespace dtof {

struct demultiplexed {
    std::vector<image_buffer<float>> subframes; ///< index = meta.subframes index [electrons]
    image_buffer<std::uint8_t> valid;           ///< 1 where every subframe was recovered
};

/// Validates the capture against the layout first, then demultiplexes each subframe.
template <class Layout>
demultiplexed demultiplex_all(const Layout& layout, const capture_meta& meta,
                              const raw_planes& raw) {
    layout.validate(meta, raw.planes);
    demultiplexed out;
    out.valid = image_buffer<std::uint8_t>(meta.width, meta.height, 1);
    image_buffer<std::uint8_t> one(meta.width, meta.height, 0);
    for (std::size_t j = 0; j < meta.subframes.size(); ++j) {
        out.subframes.emplace_back(meta.width, meta.height, 0.0f);
        layout.demultiplex(meta, raw, static_cast<int>(j), out.subframes.back().view(), one.view());
        for (std::size_t i = 0; i < one.pixels.size(); ++i)
            out.valid.pixels[i] &= one.pixels[i];
    }
    return out;
}

} // namespace dtof
