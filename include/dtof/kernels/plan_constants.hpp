#pragma once
// The few numbers of a frequency plan the pixel kernels use, in the two forms
// the kernels accept: folded at compile time from a plan template argument,
// or passed at run time (a plan read from a capture).
#include "../core/constants.hpp"
#include "../core/plan.hpp"

namespace dtof::kernels {

/// Plan constants at run time, in double; from a frequency_plan or set by hand.
struct plan_constants {
    double beat_rad_s = 0.0;     ///< D = 2 pi (l - k) / T
    double metres_per_rad = 0.0; ///< c / (2 w_g): depth per radian of phase and m/s per rad/s of dw
    double exposure_s = 0.0;     ///< T

    static constexpr plan_constants of(const frequency_plan& p) {
        return {p.beat_rad_s(), speed_of_light / (2.0 * p.illumination_rad_s()), p.exposure_s()};
    }
    friend constexpr bool operator==(const plan_constants&, const plan_constants&) = default;
};

namespace detail {

/// The float constants of the vector loop, from run-time values (an aggregate,
/// built by make_runtime_constants outside the per-instruction-set code).
struct runtime_constants {
    float beat;           // D
    float metres_per_rad; // c / (2 w_g)
    float velocity_scale; // D c / (2 w_g): v = velocity_scale * r / (r - 1)
    float half_exposure;  // T / 2
    float two_over_exposure;
};

inline runtime_constants make_runtime_constants(const plan_constants& p) {
    return {static_cast<float>(p.beat_rad_s), static_cast<float>(p.metres_per_rad),
            static_cast<float>(p.beat_rad_s * p.metres_per_rad),
            static_cast<float>(0.5 * p.exposure_s), static_cast<float>(2.0 / p.exposure_s)};
}

/// The same constants folded from a plan template argument.
template <frequency_plan P>
struct fixed_constants {
    static constexpr plan_constants pc = plan_constants::of(P);
    static constexpr float beat = static_cast<float>(pc.beat_rad_s);
    static constexpr float metres_per_rad = static_cast<float>(pc.metres_per_rad);
    static constexpr float velocity_scale = static_cast<float>(pc.beat_rad_s * pc.metres_per_rad);
    static constexpr float half_exposure = static_cast<float>(0.5 * pc.exposure_s);
    static constexpr float two_over_exposure = static_cast<float>(2.0 / pc.exposure_s);
};

} // namespace detail
} // namespace dtof::kernels
