#pragma once
// The two-bucket (PMD) pixel (model.md, "Sensor noise"): bucket A integrates
// s(t) (1 + f(t)) / 2 and bucket B s(t) (1 - f(t)) / 2. Each bucket is a
// Poisson count of photo-electrons plus dark current, clipped at the full
// well, read with Gaussian noise and quantised by the ADC; the pixel reports
// A - B (and the simulator also A + B, so saturation can be detected).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "../core/error.hpp"
#include "../core/signal.hpp"
#include "../model/forward.hpp"
#include "random.hpp"

namespace dtof::sim {

/// The light source and the waveforms: nominal harmonic series with a unit
/// fundamental (what a capture's meta.json records); the physical signals are
/// scaled by the modulation depth and the demodulation contrast.
struct illumination_model {
    /// Photons per second that a pixel collects from a white (albedo 1)
    /// Lambertian surface 1 m from the source, lit head-on.
    double photons_per_s_at_1m = 1.5e8;
    /// Ambient photons per second per pixel from a white surface (sunlight, room light).
    double ambient_photons_per_s = 2.0e6;
    /// false: every surface is lit as if 1 m from the source (no 1 / d^2). An
    /// idealisation for checking estimators whose model holds the amplitude
    /// constant while the object moves between subframes.
    bool inverse_square_falloff = true;
    /// g_1 / g_0 of the emitted light (1: the light goes fully dark once a period).
    double modulation_depth = 1.0;
    harmonic_series waveform{{{1.0, 0.0}}, 0.0}; ///< nominal illumination harmonics, n = 1, 2, ...
};

struct sensor_model {
    double quantum_efficiency = 0.35;     ///< electrons per photon
    double full_well_e = 1.0e5;           ///< bucket capacity [electrons]
    double dark_current_e_per_s = 2000.0; ///< per bucket
    double read_noise_e = 30.0;           ///< per bucket, standard deviation [electrons]
    double gain_e_per_dn = 25.0;          ///< electrons per ADC count
    int adc_bits = 12;
    /// How much of the photo-current the pixel's gates steer (|f| <= contrast).
    double demodulation_contrast = 0.7;
    harmonic_series waveform{{{1.0, 0.0}}, 0.0}; ///< nominal sensor reference harmonics
    // The exposure error, true waveforms, fixed pattern and gain: rig.hpp.

    /// The largest electron count a bucket can report: the full well, or the
    /// ADC's top code if that comes first.
    double capacity_e() const {
        const double adc_top = (std::ldexp(1.0, adc_bits) - 1.0) * gain_e_per_dn;
        return std::min(full_well_e, adc_top);
    }
};

/// Sets the light so that a pixel collects `electrons` (A + B, per exposure
/// `exposure_s`) from a white surface 1 m from the source, lit head-on: a light
/// level given by what the sensor sees rather than by the source's power.
inline void set_light_electrons(illumination_model& light, const sensor_model& sensor,
                                double electrons, double exposure_s) {
    if (!(electrons > 0) || !std::isfinite(electrons) || !(exposure_s > 0))
        throw domain_error("set_light_electrons: the electrons per exposure (" +
                           std::to_string(electrons) + ") and the exposure (" +
                           std::to_string(exposure_s) + " s) must be positive and finite");
    light.photons_per_s_at_1m = electrons / (sensor.quantum_efficiency * exposure_s);
}

/// Sets the bucket capacity, and the ADC gain so that its top code is the full
/// well (a brighter light needs both, or every bucket clips).
inline void set_full_well(sensor_model& sensor, double full_well_e) {
    if (!(full_well_e > 0) || !std::isfinite(full_well_e))
        throw domain_error("set_full_well: the full well must be a positive number of electrons, "
                           "got " +
                           std::to_string(full_well_e));
    sensor.full_well_e = full_well_e;
    sensor.gain_e_per_dn = full_well_e / (std::ldexp(1.0, sensor.adc_bits) - 1.0);
}

/// One pixel's reading of one subframe [electrons].
struct pixel_reading {
    double difference_e = 0.0; ///< A - B
    double sum_e = 0.0;        ///< A + B
};

/// Reads the buckets: `expected` holds the mean photo-electrons of A and B.
/// Without `noise`, the reading is the exact expectation (dark current
/// included, full-well clipping applied, no quantisation).
inline pixel_reading read_buckets(const sensor_model& sensor, const bucket_reading& expected,
                                  double exposure_s, random_source* noise) {
    const double dark = sensor.dark_current_e_per_s * exposure_s;
    const double capacity = sensor.capacity_e();
    auto one = [&](double mean_photo) {
        const double mean = std::max(mean_photo, 0.0) + dark;
        if (!noise) return std::min(mean, capacity);
        double e = static_cast<double>(noise->poisson(mean));
        e = std::min(e, sensor.full_well_e); // the well overflows
        e += sensor.read_noise_e * noise->normal();
        const double top = std::ldexp(1.0, sensor.adc_bits) - 1.0;
        const double dn = std::clamp(std::nearbyint(e / sensor.gain_e_per_dn), 0.0, top);
        return dn * sensor.gain_e_per_dn;
    };
    const double a = one(expected.a);
    const double b = one(expected.b);
    return {a - b, a + b};
}

} // namespace dtof::sim
