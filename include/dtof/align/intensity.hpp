#pragma once
// The image the flow is computed on. A + B (the capture's intensity planes)
// is the total charge of a pixel, the same for every subframe whatever its
// sensor frequency and phase (only A - B depends on them), so brightness
// constancy holds between heterodyne and homodyne subframes; A - B does not
// give it (h0 is near zero where m0 is large). A + B is shot-noise limited,
// variance ~ A + B: its square root has a noise of about 1/2 everywhere
// (the Anscombe transform), so the flow's data term weighs a dark and a
// bright region alike, and the flow's regularisation has one meaning.
#include <cmath>
#include <limits>

#include "../core/view.hpp"

namespace dtof {

/// sqrt(max(A + B, 0)) [sqrt(electrons)]; non-finite pixels stay NaN.
inline image_buffer<float> flow_image_of_intensity(image_view<const float> a_plus_b) {
    require_valid(a_plus_b, "flow_image_of_intensity: intensity");
    image_buffer<float> out(a_plus_b.width, a_plus_b.height);
    for (int y = 0; y < a_plus_b.height; ++y)
        for (int x = 0; x < a_plus_b.width; ++x) {
            const float v = a_plus_b(x, y);
            out(x, y) = std::isfinite(v) ? std::sqrt(std::fmax(v, 0.0f))
                                         : std::numeric_limits<float>::quiet_NaN();
        }
    return out;
}

} // namespace dtof
