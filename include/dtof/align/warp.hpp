#pragma once
// Resampling a subframe's plane onto the reference subframe: for every
// reference pixel p, out(p) = moving(p + u(p)), bilinear (sample.hpp). A
// pixel with no source (outside the frame, next to no data, or dropped by the
// optional keep mask, e.g. an occlusion) is NaN, which is what the
// reconstruction treats as no data.
#include <cstdint>
#include <limits>

#include "../core/view.hpp"
#include "flow_field.hpp"
#include "sample.hpp"

namespace dtof {

/// Writes the warped plane into `out` (the flow's size; it may not alias `moving`).
inline void warp_bilinear(image_view<const float> moving, const flow_field& flow,
                          image_view<float> out, image_view<const std::uint8_t> keep = {}) {
    require_size(moving, flow.width(), flow.height(), "warp_bilinear: moving plane");
    require_size(out, flow.width(), flow.height(), "warp_bilinear: output");
    require_size(flow.dy.view(), flow.width(), flow.height(), "warp_bilinear: flow dy");
    const bool masked = keep.data != nullptr || !keep.empty();
    if (masked) require_size(keep, flow.width(), flow.height(), "warp_bilinear: keep mask");
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            if (masked && !keep(x, y)) {
                out(x, y) = std::numeric_limits<float>::quiet_NaN();
                continue;
            }
            out(x, y) =
                detail::sample_bilinear_inside(moving, x + static_cast<double>(flow.dx(x, y)),
                                               y + static_cast<double>(flow.dy(x, y)));
        }
}

/// The warped plane as a new image.
inline image_buffer<float> warp_bilinear(image_view<const float> moving, const flow_field& flow,
                                         image_view<const std::uint8_t> keep = {}) {
    image_buffer<float> out(flow.width(), flow.height());
    warp_bilinear(moving, flow, out.view(), keep);
    return out;
}

} // namespace dtof
