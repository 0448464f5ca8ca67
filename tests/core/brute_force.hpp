#pragma once
// An independent reference for the correlation integral: the integrand
// f(t) s(t) evaluated pointwise from the signal definitions (model.md,
// Conventions), phases reduced in long double, integrated by composite 16-point Gauss-Legendre
// quadrature. Shares no code with dtof's closed forms.
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace dtof_test {

struct bf_harmonic {
    long double amp, phase;
};

struct bf_problem {
    long double f_sensor, psi, f_illum, t0, T;
    std::vector<bf_harmonic> sensor{{1.0L, 0.0L}}, illum{{1.0L, 0.0L}};
    long double illum_dc = 0.0L, a = 1.0L, b = 0.0L;
    long double L0 = 0.0L, Ldot = 0.0L; ///< path length at t0 and its rate
};

inline long double cycles_phase(long double f, long double t) {
    const long double c = f * t;
    return 2.0L * 3.14159265358979323846264338327950288L * (c - std::floor(c));
}

inline long double integrand(const bf_problem& p, long double t, bool with_sensor) {
    constexpr long double c_light = 299792458.0L;
    const long double L = p.L0 + p.Ldot * (t - p.t0);
    const long double te = t - L / c_light; // emission time
    long double g = p.illum_dc;
    const long double xg = cycles_phase(p.f_illum, te);
    for (std::size_t n = 0; n < p.illum.size(); ++n)
        g += p.illum[n].amp * std::cos(static_cast<double>(static_cast<long double>(n + 1) * xg + p.illum[n].phase));
    const long double s = p.a * g + p.b;
    if (!with_sensor) return s;
    const long double xs = cycles_phase(p.f_sensor, t);
    long double f = 0.0L;
    for (std::size_t m = 0; m < p.sensor.size(); ++m)
        f += p.sensor[m].amp * std::cos(static_cast<double>(static_cast<long double>(m + 1) * (xs + p.psi) +
                                                            p.sensor[m].phase));
    return f * s;
}

/// integral over [t0, t0 + T] with `panels` x 16 samples.
inline long double brute_force(const bf_problem& p, std::size_t panels, bool with_sensor = true) {
    // 16-point Gauss-Legendre nodes and weights on [-1, 1] (positive half).
    static constexpr std::array<long double, 8> x{
        0.0950125098376374401853193354249581L, 0.2816035507792589132304605014604961L,
        0.4580167776572273863424194429835775L, 0.6178762444026437484466717640487910L,
        0.7554044083550030338951011948474422L, 0.8656312023878317438804678977123931L,
        0.9445750230732325760779884155346083L, 0.9894009349916499325961541734503326L};
    static constexpr std::array<long double, 8> w{
        0.1894506104550684962853967232082831L, 0.1826034150449235888667636679692199L,
        0.1691565193950025381893120790303599L, 0.1495959888165767320815017305474785L,
        0.1246289712555338720524762821920164L, 0.0951585116824927848099251076022462L,
        0.0622535239386478928628438369943776L, 0.0271524594117540948517805724560181L};
    const long double h = p.T / static_cast<long double>(panels);
    long double total = 0.0L;
    for (std::size_t i = 0; i < panels; ++i) {
        const long double mid = p.t0 + (static_cast<long double>(i) + 0.5L) * h;
        long double acc = 0.0L;
        for (std::size_t j = 0; j < 8; ++j) {
            acc += w[j] * (integrand(p, mid - 0.5L * h * x[j], with_sensor) +
                           integrand(p, mid + 0.5L * h * x[j], with_sensor));
        }
        total += 0.5L * h * acc;
    }
    return total;
}

} // namespace dtof_test
