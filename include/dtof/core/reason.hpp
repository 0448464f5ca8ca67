#pragma once
// Why a pixel has no value: one code per pixel, the first cause that applies,
// shared by the kernels (kernels/reason.hpp maps their bit masks onto it), the
// model fit, the pipeline and the result folder's reason.npy (uint8, these
// values; docs/capture-format.md).
#include <cstdint>
#include <string_view>

namespace dtof {

enum class pixel_reason : std::uint8_t {
    ok = 0,
    no_data = 1,       ///< a subframe could not be recovered there (outside sensor 1, not finite)
    saturated = 2,     ///< a bucket reached the full well (or the ADC's top code) in some subframe
    low_signal = 3,    ///< the estimator's denominator is below min_snr noise sigmas (or exactly 0)
    ambiguous = 4,     ///< several (velocity, depth) explain the measurements within their noise
    not_converged = 5, ///< the fit found no solution that explains the data within its noise
    out_of_range = 6,  ///< |v| above max_speed_mps, or the ratio at or beyond its pole
};
inline constexpr int pixel_reason_count = 7;

constexpr std::string_view to_string(pixel_reason r) {
    switch (r) {
    case pixel_reason::ok:
        return "ok";
    case pixel_reason::no_data:
        return "no_data";
    case pixel_reason::saturated:
        return "saturated";
    case pixel_reason::low_signal:
        return "low_signal";
    case pixel_reason::ambiguous:
        return "ambiguous";
    case pixel_reason::not_converged:
        return "not_converged";
    case pixel_reason::out_of_range:
        return "out_of_range";
    }
    return "unknown";
}

} // namespace dtof
