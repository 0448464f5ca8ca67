// The rig model recovered from a sweep rendered with the exact forward model
// of a rig whose two signals carry harmonics up to the 5th (each its own
// series: the fit knows only their products), an exposure of T (1 + eps), a
// per-pixel modulation delay and per-pixel light.
#include <cmath>
#include <complex>
#include <vector>

#include <doctest/doctest.h>

#include <dtof/calibrate/rig_model.hpp>
#include <dtof/model/forward.hpp>

#include "rig.hpp"

namespace {

using namespace dtof;

struct synthetic_rig {
    harmonic_series light{{{1.0, 0.0}, {0.04, 0.3}, {0.2, pi}, {0.0, 0.0}, {0.08, 0.0}}, 1.0};
    harmonic_series sensor{{{1.0, 0.0}, {0.03, 0.4}, {0.15, pi}, {0.02, 1.0}, {0.05, 0.0}}, 0.0};
    double eps = 3e-4;
    int width = 20, height = 15;
    double focal_px = 20.0;
    double plane_z_m = 1.25;
    std::vector<double> delay_rad, gain;

    explicit synthetic_rig(std::uint64_t seed = 7) {
        rig::gaussian g(seed);
        for (int i = 0; i < width * height; ++i) {
            delay_rad.push_back(g.uniform(-0.1, 0.1));
            gain.push_back(g.uniform(0.9, 1.1));
        }
    }
    double ray_distance(int x, int y) const {
        const double u = (x + 0.5 - 0.5 * width) / focal_px,
                     v = (y + 0.5 - 0.5 * height) / focal_px;
        return plane_z_m * std::sqrt(1.0 + u * u + v * v);
    }
    image_buffer<float> depth_map() const {
        image_buffer<float> d(width, height);
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x)
                d(x, y) = static_cast<float>(ray_distance(x, y));
        return d;
    }
    /// The product g_k c_k e^{i (sensor phase - light phase)}: what the fit should find.
    std::complex<double> product(int k) const {
        return std::polar(light.amplitude(k) * sensor.amplitude(k),
                          sensor.phase(k) - light.phase(k));
    }
};

capture_meta three_subframes(int w, int h) {
    capture_meta m;
    m.width = w;
    m.height = h;
    m.exposure_s = 1.5e-3;
    m.illumination_hz = 30e6;
    const double fh = 30e6 + 1.0 / m.exposure_s;
    m.subframes = {{fh, 0.0, 0.0, 0}, {30e6, 0.0, 3e-3, 1}, {30e6, pi / 2, 6e-3, 2}};
    return m;
}

std::vector<sweep_frame> render_sweep(const synthetic_rig& r, const capture_meta& nominal,
                                      int phases, std::vector<double> offsets_hz) {
    const measurement_model<harmonic_series, harmonic_series> model{
        nominal.illumination_hz, nominal.exposure_s * (1.0 + r.eps), r.sensor, r.light, 1e6};
    std::vector<sweep_frame> sweep;
    for (double df : offsets_hz)
        for (int k = 0; k < phases; ++k) {
            sweep_frame f;
            f.meta = nominal;
            f.step.phase_offset_rad = two_pi * k / phases;
            f.step.frequency_offset_hz = df;
            for (auto& s : f.meta.subframes) {
                s.sensor_frequency_hz += df;
                s.phase_rad += f.step.phase_offset_rad;
            }
            for (const auto& s : f.meta.subframes) {
                image_buffer<float> v(r.width, r.height);
                for (int y = 0; y < r.height; ++y)
                    for (int x = 0; x < r.width; ++x) {
                        const std::size_t i = static_cast<std::size_t>(y * r.width + x);
                        const exposure_window w{s.sensor_frequency_hz, s.phase_rad + r.delay_rad[i],
                                                s.start_s, model.exposure_s};
                        v(x, y) = static_cast<float>(model.difference(
                            w,
                            received_light::colocated(r.gain[i] / std::pow(r.ray_distance(x, y), 2),
                                                      0.0, r.ray_distance(x, y), 0.0)));
                    }
                f.values.push_back(std::move(v));
                f.valid.push_back(image_buffer<std::uint8_t>(r.width, r.height, 1));
            }
            sweep.push_back(std::move(f));
        }
    return sweep;
}

} // namespace

TEST_CASE("the rig model recovers the harmonics' products, the exposure and the fixed pattern") {
    const synthetic_rig r;
    const capture_meta nominal = three_subframes(r.width, r.height);
    const auto sweep = render_sweep(r, nominal, 8, {0.0, 4.0, -4.0});
    const auto depth = r.depth_map();
    const rig_model_fit fit = fit_rig_model(sweep, depth.view());
    REQUIRE(fit.parameters.correlation_harmonics.size() == 5);
    const std::complex<double> a1 = r.product(1);
    for (int k = 1; k <= 5; ++k) {
        const auto& h = fit.parameters.correlation_harmonics[static_cast<std::size_t>(k - 1)];
        const std::complex<double> got = std::polar(h.amplitude, h.phase_rad);
        const std::complex<double> want = r.product(k) / a1;
        INFO("harmonic " << k << ": fitted " << got << ", true " << want);
        CHECK(std::abs(got - want) < 2e-4);
    }
    const double T_true = nominal.exposure_s * (1.0 + r.eps);
    // The exposure trades against the reference's leak of constant light (both
    // move the static heterodyne reading): determined to a tenth of its error.
    INFO("exposure " << fit.parameters.exposure_s << " true " << T_true);
    CHECK(std::fabs(fit.parameters.exposure_s / T_true - 1.0) < 3e-5);
    double worst = 0.0;
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x)
            worst =
                std::max(worst, std::fabs(fit.fixed_pattern_rad(x, y) -
                                          r.delay_rad[static_cast<std::size_t>(y * r.width + x)]));
    INFO("worst fixed-pattern error " << worst << " rad");
    CHECK(worst < 1e-4);
    INFO("rms residual " << fit.residuals.rms_e);
    CHECK(fit.residuals.pixels == static_cast<std::size_t>(r.width * r.height));
}
