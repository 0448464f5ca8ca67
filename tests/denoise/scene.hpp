#pragma once
// Synthetic velocity maps with known truth for the denoising tests: a static
// background, two moving planes (one with a slanted edge) and a disc, each
// at its own depth; Gaussian velocity noise drawn here.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <dtof/core/view.hpp>

namespace scene {

constexpr int width = 128, height = 96;

/// Truth [m/s]: background 0, plane A +5, plane B -5, disc +10.
inline double velocity(int x, int y) {
    const double dx = x - 90.3, dy = y - 60.7;
    if (dx * dx + dy * dy < 14.5 * 14.5) return 10.0;
    if (x >= 10 && x < 60 && y >= 12 && y < 50) return 5.0;
    if (x + 0.35 * y >= 40 && x < 75 && y >= 58 && y < 90) return -5.0;
    return 0.0;
}
/// Depth [m] of the same objects: background 4, plane A 2 (tilted), plane B 2.5, disc 1.5.
inline double depth(int x, int y) {
    const double v = velocity(x, y);
    if (v == 10.0) return 1.5;
    if (v == 5.0) return 2.0 + 0.002 * x;
    if (v == -5.0) return 2.5;
    return 4.0;
}
/// A smooth amplitude: vignetting times a horizontal albedo pattern, 0.25 .. 1.5.
inline double amplitude(int x, int y) {
    const double r2 = (x - 64.0) * (x - 64.0) + (y - 48.0) * (y - 48.0);
    return (0.4 + 0.6 * std::exp(-r2 / (2 * 50.0 * 50.0))) * (1.0 + 0.5 * std::sin(0.2 * x));
}

/// Pixels within 2 pixels (Chebyshev) of a velocity discontinuity.
inline std::vector<bool> edge_band() {
    std::vector<bool> band(width * height, false);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int j = -2; j <= 2; ++j)
                for (int i = -2; i <= 2; ++i) {
                    const int X = x + i, Y = y + j;
                    if (X >= 0 && Y >= 0 && X < width && Y < height &&
                        velocity(X, Y) != velocity(x, y))
                        band[y * width + x] = true;
                }
    return band;
}

class gaussian {
  public:
    explicit gaussian(std::uint64_t seed) : engine_(seed) {}
    double operator()() {
        const double u1 = (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53;
        const double u2 = (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53;
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
    }

  private:
    std::mt19937_64 engine_;
};

/// Noisy velocity map: sigma_at_unit / amplitude per pixel (amplitude 1 if uniform).
inline dtof::image_buffer<float> noisy_velocity(double sigma, bool amplitude_dependent,
                                                std::uint64_t seed,
                                                double reference_amplitude = 1.0) {
    gaussian g(seed);
    dtof::image_buffer<float> v(width, height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const double s =
                amplitude_dependent ? sigma * reference_amplitude / amplitude(x, y) : sigma;
            v(x, y) = static_cast<float>(velocity(x, y) + s * g());
        }
    return v;
}

struct errors {
    double all = 0, interior = 0, band = 0, band_p99 = 0;
};

/// RMSE over all, the interior (beyond 2 px of an edge) and the edge band,
/// and the 99th percentile of |error| in the band.
inline errors rmse(const dtof::image_buffer<float>& v) {
    static const auto band = edge_band();
    double s_all = 0, s_in = 0, s_band = 0;
    int n_in = 0, n_band = 0;
    std::vector<double> band_abs;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const double e = v(x, y) - velocity(x, y);
            s_all += e * e;
            if (band[y * width + x]) {
                s_band += e * e;
                ++n_band;
                band_abs.push_back(std::fabs(e));
            } else {
                s_in += e * e;
                ++n_in;
            }
        }
    std::sort(band_abs.begin(), band_abs.end());
    return {std::sqrt(s_all / (width * height)), std::sqrt(s_in / n_in), std::sqrt(s_band / n_band),
            band_abs[band_abs.size() * 99 / 100]};
}

} // namespace scene
