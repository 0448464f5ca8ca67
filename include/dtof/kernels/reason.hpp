#pragma once
// Why a pixel is invalid: one bit per cause, several may be set. A pixel with
// any bit set has NaN in every output map.
#include <cstdint>
#include <string>

#include "../core/reason.hpp"

namespace dtof::kernels {

namespace reason {
inline constexpr std::uint8_t none = 0;
/// the estimator's denominator magnitude is 0 (below 1e-15 input units, far below one electron)
inline constexpr std::uint8_t zero_signal = 1;
inline constexpr std::uint8_t low_amplitude = 2; ///< magnitude below pixel_options::min_magnitude_e
inline constexpr std::uint8_t saturated =
    4; ///< an input at the saturation code, or flagged by the mask
inline constexpr std::uint8_t out_of_range =
    8; ///< r >= 1, |v| above max_speed_mps, or beyond the sinc lobe
/// an input sample is NaN, infinite, or beyond 1e18 (float input only: where products of two
/// samples would overflow float)
inline constexpr std::uint8_t not_finite = 16;
} // namespace reason

/// The pixel_reason (core/reason.hpp) of a kernel's mask: the first cause that applies.
constexpr pixel_reason pixel_reason_of_mask(std::uint8_t mask) {
    if (mask == reason::none) return pixel_reason::ok;
    if (mask & reason::not_finite) return pixel_reason::no_data;
    if (mask & reason::saturated) return pixel_reason::saturated;
    if (mask & (reason::zero_signal | reason::low_amplitude)) return pixel_reason::low_signal;
    return pixel_reason::out_of_range;
}

/// "zero_signal|saturated" style text for a reason mask ("ok" for none).
inline std::string describe_reason(std::uint8_t r) {
    if (r == reason::none) return "ok";
    std::string out;
    auto add = [&](std::uint8_t bit, const char* name) {
        if (r & bit) out += (out.empty() ? "" : "|") + std::string(name);
    };
    add(reason::zero_signal, "zero_signal");
    add(reason::low_amplitude, "low_amplitude");
    add(reason::saturated, "saturated");
    add(reason::out_of_range, "out_of_range");
    add(reason::not_finite, "not_finite");
    if (r & ~0x1Fu) out += (out.empty() ? "" : "|") + std::string("unknown");
    return out;
}

} // namespace dtof::kernels
