#pragma once
// Object trajectories: a translation of the object's reference point,
//     p(t) = start + velocity t + swing sin(2 pi f t + phase),
// which covers a fixed object (all zero), uniform motion, and a back-and-forth
// (sinusoidal) motion. t is seconds from the capture's phase origin; metres,
// metres per second.
#include "../core/constants.hpp"
#include "geometry.hpp"

#include <cmath>

namespace dtof::sim {

struct trajectory {
    vec3 start{};          ///< position at t = 0 (minus the swing term) [m]
    vec3 velocity{};       ///< uniform part [m/s]
    vec3 swing{};          ///< amplitude of the sinusoidal part [m]
    double swing_hz = 0.0; ///< its frequency [Hz]
    double swing_phase_rad = 0.0;

    static constexpr trajectory fixed(vec3 at) { return {at, {}, {}, 0.0, 0.0}; }
    static constexpr trajectory uniform(vec3 at, vec3 velocity) {
        return {at, velocity, {}, 0.0, 0.0};
    }
    /// Oscillates about `centre` with amplitude `swing`; at t = 0 it is at the
    /// centre moving along +swing.
    static constexpr trajectory oscillating(vec3 centre, vec3 swing, double hz) {
        return {centre, {}, swing, hz, 0.0};
    }

    vec3 position(double t) const {
        return start + velocity * t + swing * std::sin(two_pi * swing_hz * t + swing_phase_rad);
    }
    vec3 rate(double t) const {
        return velocity +
               swing * (two_pi * swing_hz * std::cos(two_pi * swing_hz * t + swing_phase_rad));
    }
};

} // namespace dtof::sim
