#pragma once
// Occlusions: a reference pixel whose surface is hidden (or has left the
// frame) in the other subframe has no true source there, and the flow at it
// is a guess. The forward field u (reference -> moving) and the backward
// field b (moving -> reference) then disagree: for a visible point,
// u(p) + b(p + u(p)) = 0. Pixels where that sum exceeds a tolerance, or
// where p + u(p) falls outside the frame, are marked as having no source.
#include <cmath>
#include <cstdint>
#include <string>

#include "../core/error.hpp"
#include "../core/view.hpp"
#include "flow_field.hpp"
#include "sample.hpp"

namespace dtof {

/// 1 where forward and backward flow agree within `tolerance_px` [pixels], else 0.
inline image_buffer<std::uint8_t>
consistent_flow_mask(const flow_field& forward, const flow_field& backward, double tolerance_px) {
    if (forward.width() != backward.width() || forward.height() != backward.height())
        throw domain_error(
            "consistent_flow_mask: forward flow is " + std::to_string(forward.width()) + " x " +
            std::to_string(forward.height()) + ", backward flow " +
            std::to_string(backward.width()) + " x " + std::to_string(backward.height()));
    if (!(tolerance_px > 0))
        throw domain_error("consistent_flow_mask: tolerance " + std::to_string(tolerance_px) +
                           " pixels; expected > 0");
    image_buffer<std::uint8_t> keep(forward.width(), forward.height(), 0);
    for (int y = 0; y < forward.height(); ++y)
        for (int x = 0; x < forward.width(); ++x) {
            const double ux = forward.dx(x, y), uy = forward.dy(x, y);
            const double bx = detail::sample_bilinear_inside(backward.dx.view(), x + ux, y + uy);
            const double by = detail::sample_bilinear_inside(backward.dy.view(), x + ux, y + uy);
            if (!std::isfinite(bx) || !std::isfinite(by)) continue; // outside the frame
            keep(x, y) = std::hypot(ux + bx, uy + by) <= tolerance_px ? 1 : 0;
        }
    return keep;
}

} // namespace dtof
