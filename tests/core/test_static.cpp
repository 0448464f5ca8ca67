#include <doctest/doctest.h>

#include <cmath>
#include <dtof/core/orthogonality.hpp>
#include <dtof/core/plan.hpp>

using namespace dtof;

// A static scene reads zero in the heterodyne subframe, for every valid plan,
// with DC, ambient light and harmonics; an exposure of T (1 + 1e-3) does not.
TEST_CASE("static scenes read zero for valid plans") {
    const frequency_plan plans[] = {make_plan(30e6, 1.5e-3), make_plan(20e6, 1e-3, 1), make_plan(60e6, 0.5e-3, 2),
                                    make_plan(30e6, 1.5e-3, -1), make_plan(80e6, 2e-3, 3), make_plan(10e6, 4e-3, 16)};
    auto sensor = square_wave<5>();
    auto light = square_wave<5>(1.0);
    light.coefficients[1] = {0.1, 0.4}; // an even harmonic too
    for (const auto& p : plans) {
        const double T = p.exposure_s();
        for (double start : {0.0, 3.0 * T, 0.37e-3}) {
            INFO("k=" << p.k << " l=" << p.l << " start=" << start);
            CHECK(static_leakage(sinusoid{}, sinusoid{1.0}, p.heterodyne_hz(), p.illumination_hz(), T, start, 5.0) < 1e-9);
            CHECK(static_leakage(sensor, light, p.heterodyne_hz(), p.illumination_hz(), T, start, 5.0) < 1e-9);
            // broken orthogonality: the same plan integrated over T (1 + 1e-3)
            const double broken = static_leakage(sinusoid{}, sinusoid{1.0}, p.heterodyne_hz(), p.illumination_hz(),
                                                 T * (1 + 1e-3), start, 5.0);
            CHECK(broken > 1e-4);
        }
    }
}
