#pragma once
// Physical constants and units used throughout dtof. All quantities are SI:
// seconds, hertz, metres, metres per second, radians.

namespace dtof {

/// Speed of light in vacuum [m/s] (exact by the SI definition of the metre).
inline constexpr double speed_of_light = 299'792'458.0;

inline constexpr double pi = 3.14159265358979323846264338327950288;
inline constexpr double two_pi = 2.0 * pi;

} // namespace dtof
