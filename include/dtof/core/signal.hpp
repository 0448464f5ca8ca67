#pragma once
// Periodic signal models (model.md, Conventions): the illumination
//     g(x) = g_0 + sum_{n>=1} g_n cos(n x + theta_n)
// and the zero-mean sensor reference
//     f(x) = sum_{m>=1} c_m cos(m x + eta_m),
// with x = w t the fundamental's phase. One concept covers a pure sinusoid, a
// fixed-size harmonic series (constexpr) and a run-time series (from a file or
// from samples of one measured period).
#include <array>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "constants.hpp"
#include "error.hpp"

namespace dtof {

/// One Fourier coefficient: amplitude and phase [rad].
struct harmonic {
    double amplitude = 0.0;
    double phase_rad = 0.0;
    friend constexpr bool operator==(const harmonic&, const harmonic&) = default;
};

/// A periodic signal: its DC level and harmonics n = 1 .. harmonic_count().
template <class S>
concept periodic_signal = requires(const S& s, std::size_t n) {
    { s.harmonic_count() } -> std::convertible_to<std::size_t>;
    { s.amplitude(n) } -> std::convertible_to<double>;
    { s.phase(n) } -> std::convertible_to<double>;
    { s.dc() } -> std::convertible_to<double>;
};

/// cos(x) + dc: a pure sinusoid of unit amplitude.
struct sinusoid {
    double offset = 0.0;
    constexpr std::size_t harmonic_count() const { return 1; }
    constexpr double amplitude(std::size_t n) const { return n == 1 ? 1.0 : 0.0; }
    constexpr double phase(std::size_t) const { return 0.0; }
    constexpr double dc() const { return offset; }
};

/// N harmonics known at compile time; usable in constant expressions.
template <std::size_t N>
struct harmonic_signal {
    std::array<harmonic, N> coefficients{}; ///< index n - 1 holds harmonic n
    double offset = 0.0;
    constexpr std::size_t harmonic_count() const { return N; }
    constexpr double amplitude(std::size_t n) const {
        return n >= 1 && n <= N ? coefficients[n - 1].amplitude : 0.0;
    }
    constexpr double phase(std::size_t n) const {
        return n >= 1 && n <= N ? coefficients[n - 1].phase_rad : 0.0;
    }
    constexpr double dc() const { return offset; }
};

/// Harmonics known at run time (read from a capture, fitted from samples).
struct harmonic_series {
    std::vector<harmonic> coefficients; ///< index n - 1 holds harmonic n
    double offset = 0.0;
    std::size_t harmonic_count() const { return coefficients.size(); }
    double amplitude(std::size_t n) const {
        return n >= 1 && n <= coefficients.size() ? coefficients[n - 1].amplitude : 0.0;
    }
    double phase(std::size_t n) const {
        return n >= 1 && n <= coefficients.size() ? coefficients[n - 1].phase_rad : 0.0;
    }
    double dc() const { return offset; }
};

/// A square wave (even about x = 0) truncated to N harmonics, scaled so the
/// fundamental has unit amplitude: odd n only, amplitude 1/n, sign alternating
/// (phase pi for n = 3, 7, 11, ...).
template <std::size_t N>
constexpr harmonic_signal<N> square_wave(double offset = 0.0) {
    harmonic_signal<N> s{};
    s.offset = offset;
    for (std::size_t n = 1; n <= N; ++n) {
        if (n % 2 == 1)
            s.coefficients[n - 1] = {1.0 / static_cast<double>(n), (n % 4 == 3) ? pi : 0.0};
    }
    return s;
}

/// A triangle wave (even about x = 0) truncated to N harmonics, unit fundamental:
/// odd n only, amplitude 1/n^2, all in phase.
template <std::size_t N>
constexpr harmonic_signal<N> triangle_wave(double offset = 0.0) {
    harmonic_signal<N> s{};
    s.offset = offset;
    for (std::size_t n = 1; n <= N; ++n) {
        if (n % 2 == 1)
            s.coefficients[n - 1] = {1.0 / static_cast<double>(n * n), 0.0};
    }
    return s;
}

/// The signal's value at fundamental phase x [rad].
template <periodic_signal S>
constexpr double evaluate(const S& s, double x) {
    double v = s.dc();
    for (std::size_t n = 1; n <= s.harmonic_count(); ++n)
        v += s.amplitude(n) * std::cos(static_cast<double>(n) * x + s.phase(n));
    return v;
}

/// Harmonics of one measured period sampled uniformly at x_j = 2 pi j / M
/// (a discrete Fourier transform). Needs M > 2 N samples so no harmonic aliases.
inline harmonic_series harmonics_from_period(std::span<const double> samples, std::size_t N) {
    const std::size_t M = samples.size();
    if (N == 0) throw domain_error("harmonics_from_period: ask for at least one harmonic");
    if (M <= 2 * N)
        throw domain_error("harmonics_from_period: " + std::to_string(M) + " samples cannot resolve " +
                           std::to_string(N) + " harmonics; need more than " + std::to_string(2 * N));
    harmonic_series out;
    double mean = 0.0;
    for (double v : samples) {
        if (!std::isfinite(v)) throw domain_error("harmonics_from_period: a sample is not finite");
        mean += v;
    }
    out.offset = mean / static_cast<double>(M);
    out.coefficients.resize(N);
    for (std::size_t n = 1; n <= N; ++n) {
        double re = 0.0, im = 0.0;
        for (std::size_t j = 0; j < M; ++j) {
            // reduce n j / M exactly in integers before scaling by 2 pi
            const double x = two_pi * static_cast<double>((n * j) % M) / static_cast<double>(M);
            re += samples[j] * std::cos(x);
            im -= samples[j] * std::sin(x);
        }
        re *= 2.0 / static_cast<double>(M);
        im *= 2.0 / static_cast<double>(M);
        out.coefficients[n - 1] = {std::hypot(re, im), std::atan2(im, re)};
    }
    return out;
}

/// Any signal model as a run-time series.
template <periodic_signal S>
harmonic_series to_series(const S& s) {
    harmonic_series out;
    out.offset = s.dc();
    for (std::size_t n = 1; n <= s.harmonic_count(); ++n) out.coefficients.push_back({s.amplitude(n), s.phase(n)});
    return out;
}

} // namespace dtof
