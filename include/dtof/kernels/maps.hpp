#pragma once
// What the pixel kernels read and write. Inputs are planes of A - B per
// subframe: float32 [electrons], or uint16 digital numbers converted as
// electrons = gain (dn - offset). Outputs are float32 maps and a uint8 reason
// mask (reason.hpp). Every view is caller-owned and may be strided; an output
// view with a null pointer is not written.
#include <cstdint>
#include <limits>

#include "../core/view.hpp"

namespace dtof::kernels {

class row_pool;

/// Heterodyne / homodyne pair (same psi): the exact ratio estimator.
template <class Sample>
struct ratio_planes {
    image_view<const Sample> heterodyne, homodyne;
};
/// Homodyne pair at psi = 0 and pi/2.
template <class Sample>
struct homodyne_planes {
    image_view<const Sample> m0, m90;
};
/// Heterodyne and homodyne, each at psi = 0 and pi/2 (4 subframes).
template <class Sample>
struct quadrature_planes {
    image_view<const Sample> h0, h90, m0, m90;
};
/// Heterodyne at psi = 0 and homodyne at psi = 0 and pi/2 (the paper's 3 subframes).
template <class Sample>
struct ratio_depth_planes {
    image_view<const Sample> h0, m0, m90;
};

struct velocity_maps {
    image_view<float> velocity; ///< [m/s], towards the camera positive
    image_view<std::uint8_t> reason;
};
struct phase_maps {
    image_view<float> phase;     ///< [rad] in [0, 2 pi), at the homodyne exposures' midpoint
    image_view<float> depth;     ///< [m] of that phase (co-located source)
    image_view<float> magnitude; ///< [electrons] hypot(m0, m90), sinc-attenuated
    image_view<std::uint8_t> reason;
};
struct quadrature_maps {
    image_view<float> velocity;  ///< [m/s]
    image_view<float> phase;     ///< [rad] in [0, 2 pi), at the homodyne midpoint
    image_view<float> depth;     ///< [m]
    image_view<float> magnitude; ///< [electrons] |M|
    image_view<std::uint8_t> reason;
};
struct corrected_maps {
    image_view<float> velocity; ///< [m/s]
    image_view<float> phase;    ///< [rad] in [0, 2 pi), moved to t_ref with dw
    image_view<float> depth;    ///< [m] at t_ref
    image_view<float>
        amplitude; ///< [electrons per (T/2)] |M| / (T sinc(dw T / 2) / 2), the model's kappa a
    image_view<std::uint8_t> reason;
};

/// How samples are converted and judged. Defaults: float input in electrons,
/// every non-zero, finite pixel valid.
struct pixel_options {
    float gain_e_per_dn = 1.0f; ///< electrons = gain (sample - offset); uint16 and float alike
    float offset_dn = 0.0f;
    /// uint16 input: a sample at or above this code is saturated.
    std::uint16_t saturation_dn = std::numeric_limits<std::uint16_t>::max();
    /// Optional per-pixel flag (non-zero = saturated), e.g. from the A + B intensity.
    image_view<const std::uint8_t> saturation_mask{};
    /// Magnitude [electrons] below which a pixel is low_amplitude (the estimator's
    /// denominator: |m| for the ratio, |m0| for the 3-subframe depth, |M| otherwise).
    float min_magnitude_e = 0.0f;
    /// |v| [m/s] above which a pixel is out_of_range.
    float max_speed_mps = std::numeric_limits<float>::infinity();
    /// Require every float32 plane and map to be aligned to the instruction set's
    /// vector width (first pixel and row pitch) and use aligned loads and stores
    /// (domain_error otherwise). uint16 planes and uint8 masks are always read unaligned.
    bool require_aligned = false;
    /// Row-parallel execution; nullptr runs on the calling thread. Results are
    /// bit-identical either way.
    row_pool* pool = nullptr;
};

} // namespace dtof::kernels
