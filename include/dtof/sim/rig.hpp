#pragma once
// The physics of a real rig that nobody wrote down: what the renderer uses
// in place of the capture's nominal description, and what a calibration has
// to find. None of it goes into meta.json (a real camera does not know it);
// write.hpp puts it into truth files beside the capture (truth_rig.json,
// truth_fixed_pattern_rad.npy, truth_gain.npy; docs/capture-format.md).
//
//  - True waveforms: the illumination and sensor harmonic series (unit
//    fundamental, n = 1, 2, ...), used instead of the capture's nominal
//    illumination_harmonics / sensor_harmonics when not empty.
//  - Exposure error: the real exposure is T (1 + exposure_error).
//  - Fixed-pattern delay: pixel p reads its phase delta_p [rad of the
//    fundamental] late, as if its light had come c tau_p further. Its sensor
//    reference runs tau_p ahead in time,
//        f_j,p(t) = f_j(t + tau_p),   tau_p = delta_p / (2 pi f_g),
//    with f_g the capture's illumination frequency and delta_p drawn uniform
//    in [-max, max] from its own seed. Harmonic m of a subframe at sensor
//    frequency f_j, cos(m (w_j t + psi_j) + eta_m), is therefore turned by
//    +m delta_p f_j / f_g: its phase psi_j becomes psi_j + delta_p f_j / f_g
//    (delta_p f_j / f_g = delta_p up to (f_j - f_g) / f_g, 2e-5 at 30 MHz,
//    1.5 ms). Since a reading depends on psi_j + phi (model.md), a positive
//    delta_p is a larger measured phase delay: the pixel reads
//    delta_p c / (4 pi f_g) farther than it is (co-located source).
//  - Gain: pixel p converts (1 + u_p) times the light, u_p uniform in
//    [-spread, spread] from its own seed; A + B and A - B alike (dark current
//    and read noise are not scaled).
// The maps depend on the rig and the image size only: every capture rendered
// with the same rig has the same fixed pattern and gain, whatever its noise
// seed.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "../core/constants.hpp"
#include "../core/error.hpp"
#include "../core/signal.hpp"
#include "../core/view.hpp"
#include "random.hpp"

namespace dtof::sim {

struct rig {
    /// The true illumination harmonics (unit fundamental); empty: the nominal ones.
    std::vector<harmonic> illumination_harmonics;
    /// The true sensor reference harmonics (unit fundamental); empty: the nominal ones.
    std::vector<harmonic> sensor_harmonics;
    /// The real exposure is T (1 + exposure_error): the orthogonality of the
    /// plan breaks by about that much (model.md, "Orthogonal frequency design").
    double exposure_error = 0.0;
    double fixed_pattern_max_rad = 0.0; ///< delta_p uniform in [-max, max] [rad]
    std::uint64_t fixed_pattern_seed = 101;
    double gain_spread = 0.0; ///< gain 1 + uniform in [-spread, spread]
    std::uint64_t gain_seed = 202;
};

/// Nothing hidden: the nominal waveforms, the exact exposure, no fixed pattern, unit gain.
inline rig ideal_rig() {
    return {};
}

/// Nearly square waveforms, as a laser driver and a pixel's gates produce
/// them: a weak 2nd harmonic (the duty cycle is not quite 50 %), a strong
/// 3rd (a square wave's 1/3, rounded by the bandwidth to 0.2 and 0.15), a
/// small 4th and a 5th well below a square wave's 1/5. The fixed-pattern
/// maximum and gain spread are the defaults of `dtof simulate --rig square_ish`.
inline rig square_ish_rig() {
    rig r;
    r.illumination_harmonics = {{1.0, 0.0}, {0.04, 0.3}, {0.2, pi}, {0.0, 0.0}, {0.08, 0.0}};
    r.sensor_harmonics = {{1.0, 0.0}, {0.03, 0.4}, {0.15, pi}, {0.02, 1.0}, {0.05, 0.0}};
    r.fixed_pattern_max_rad = 0.1;
    r.gain_spread = 0.02;
    return r;
}

inline std::vector<std::string> rig_names() {
    return {"ideal", "square_ish"};
}

/// The rig called `name`; throws dtof::domain_error listing the known ones.
inline rig rig_preset(std::string_view name) {
    if (name == "ideal") return ideal_rig();
    if (name == "square_ish") return square_ish_rig();
    throw domain_error("unknown rig \"" + std::string(name) + "\"; known: ideal, square_ish");
}

/// Checks the rig's numbers; throws dtof::domain_error naming the bad one.
inline void validate(const rig& r) {
    auto series = [](const std::vector<harmonic>& s, const char* what) {
        for (const auto& h : s)
            if (!std::isfinite(h.amplitude) || !std::isfinite(h.phase_rad))
                throw domain_error(std::string("rig: the ") + what +
                                   " harmonics must be finite numbers");
        if (!s.empty() && s.front().amplitude != 1.0)
            throw domain_error(std::string("rig: the ") + what +
                               " harmonics must have a unit fundamental (amplitude 1), got " +
                               std::to_string(s.front().amplitude));
    };
    series(r.illumination_harmonics, "illumination");
    series(r.sensor_harmonics, "sensor");
    if (!(std::fabs(r.exposure_error) < 0.1))
        throw domain_error("rig: the exposure error must be small (|eps| < 0.1), got " +
                           std::to_string(r.exposure_error));
    if (!(r.fixed_pattern_max_rad >= 0.0) || !(r.fixed_pattern_max_rad <= pi))
        throw domain_error("rig: the fixed-pattern maximum must be 0 to pi rad, got " +
                           std::to_string(r.fixed_pattern_max_rad));
    if (!(r.gain_spread >= 0.0) || !(r.gain_spread < 1.0))
        throw domain_error("rig: the gain spread must be in [0, 1), got " +
                           std::to_string(r.gain_spread));
}

namespace detail {
inline image_buffer<float> uniform_map(int width, int height, std::uint64_t seed, double centre,
                                       double half_width) {
    image_buffer<float> m(width, height, static_cast<float>(centre));
    if (half_width == 0.0) return m;
    random_source rng(seed);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            m(x, y) = static_cast<float>(centre + half_width * (2.0 * rng.uniform() - 1.0));
    return m;
}
} // namespace detail

/// delta_p [rad of the fundamental] of every pixel, float32 [height][width]
/// (the renderer uses these float values exactly).
inline image_buffer<float> fixed_pattern_map(const rig& r, int width, int height) {
    return detail::uniform_map(width, height, r.fixed_pattern_seed, 0.0, r.fixed_pattern_max_rad);
}

/// The gain 1 + u_p of every pixel, float32 [height][width].
inline image_buffer<float> gain_map(const rig& r, int width, int height) {
    return detail::uniform_map(width, height, r.gain_seed, 1.0, r.gain_spread);
}

} // namespace dtof::sim
