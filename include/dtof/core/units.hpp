#pragma once
// Exact, structural quantities for template arguments. Clang 14 cannot take a
// double (or a class holding one) as a template argument, so compile-time
// frequency design counts in integers: microhertz, picoseconds, parts per billion.
#include <cstdint>

namespace dtof {

/// A frequency in integer microhertz (up to 9.2 THz).
struct hertz {
    std::int64_t microhertz;
    constexpr double value() const { return static_cast<double>(microhertz) * 1e-6; }
    friend constexpr bool operator==(hertz, hertz) = default;
};

/// A duration in integer picoseconds (up to 106 days).
struct duration {
    std::int64_t picoseconds;
    constexpr double value() const { return static_cast<double>(picoseconds) * 1e-12; }
    friend constexpr bool operator==(duration, duration) = default;
};

/// A relative tolerance in integer parts per billion.
struct tolerance {
    std::int64_t ppb;
    constexpr double value() const { return static_cast<double>(ppb) * 1e-9; }
    friend constexpr bool operator==(tolerance, tolerance) = default;
};

namespace detail {
constexpr std::int64_t round_to_int64(double x) {
    return x >= 0 ? static_cast<std::int64_t>(x + 0.5) : -static_cast<std::int64_t>(-x + 0.5);
}
} // namespace detail

constexpr hertz hz(double f) { return hertz{detail::round_to_int64(f * 1e6)}; }
constexpr hertz khz(double f) { return hz(f * 1e3); }
constexpr hertz mhz(double f) { return hz(f * 1e6); }
constexpr duration seconds(double t) { return duration{detail::round_to_int64(t * 1e12)}; }
constexpr duration ms(double t) { return duration{detail::round_to_int64(t * 1e9)}; }
constexpr duration us(double t) { return duration{detail::round_to_int64(t * 1e6)}; }
constexpr tolerance ppm(double x) { return tolerance{detail::round_to_int64(x * 1e3)}; }
constexpr tolerance ppb(double x) { return tolerance{detail::round_to_int64(x)}; }

} // namespace dtof
