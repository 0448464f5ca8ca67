#pragma once
// Camera presets: resolution, optics, sensor and light source of a typical
// device, and the modulation frequency and exposure it runs at.
//  - pmd19k: 160 x 120 like the PMD PhotonICs 19k-S3 of the paper's prototype
//    (large 45 um pixels), 30 MHz, 1.5 ms exposures, about 60 degrees across.
//  - vga: 640 x 480, smaller pixels (smaller full well, less read noise),
//    30 MHz, 1.5 ms exposures, the same field of view.
//  - mini: the pmd19k at 24 x 18 pixels, the same field of view: quick tries
//    and tests.
// The numbers are plausible for such devices, not a datasheet's.
#include <string>
#include <string_view>
#include <vector>

#include "../core/error.hpp"
#include "camera.hpp"
#include "sensor.hpp"

namespace dtof::sim {

struct camera_preset {
    std::string name;
    camera_model camera;
    sensor_model sensor;
    illumination_model light;
    double frequency_hz = 30e6; ///< requested illumination frequency (snapped to k / T)
    double exposure_s = 1.5e-3;
    /// Time between consecutive exposures on one sensor. A multiple of T keeps
    /// (f_h - f_g) t_j an integer for l - k = 1, i.e. the generator stays
    /// phase-synchronous with every exposure.
    double subframe_spacing_s = 3e-3;
};

inline camera_preset pmd19k() {
    camera_preset p;
    p.name = "pmd19k";
    p.camera = camera_model{160, 120, pinhole{140.0, 79.5, 59.5}, {}};
    p.sensor.quantum_efficiency = 0.35;
    p.sensor.full_well_e = 1.0e5;
    p.sensor.dark_current_e_per_s = 2000.0;
    p.sensor.read_noise_e = 30.0;
    p.sensor.gain_e_per_dn = 25.0;
    p.sensor.adc_bits = 12;
    p.sensor.demodulation_contrast = 0.7;
    p.light.photons_per_s_at_1m = 1.5e8; // ~ 7.9e4 photo-electrons per exposure at 1 m, albedo 1
    p.light.ambient_photons_per_s = 2.0e6;
    p.frequency_hz = 30e6;
    p.exposure_s = 1.5e-3;
    p.subframe_spacing_s = 3e-3;
    return p;
}

inline camera_preset vga() {
    camera_preset p;
    p.name = "vga";
    p.camera = camera_model{640, 480, pinhole{560.0, 319.5, 239.5}, {}};
    p.sensor.quantum_efficiency = 0.30;
    p.sensor.full_well_e = 5.0e4;
    p.sensor.dark_current_e_per_s = 500.0;
    p.sensor.read_noise_e = 12.0;
    p.sensor.gain_e_per_dn = 12.5;
    p.sensor.adc_bits = 12;
    p.sensor.demodulation_contrast = 0.8;
    p.light.photons_per_s_at_1m = 1.2e8; // ~ 5.4e4 photo-electrons per exposure at 1 m
    p.light.ambient_photons_per_s = 1.0e6;
    p.frequency_hz = 30e6;
    p.exposure_s = 1.5e-3;
    p.subframe_spacing_s = 3e-3;
    return p;
}

inline camera_preset mini() {
    camera_preset p = pmd19k();
    p.name = "mini";
    p.camera = camera_model{24, 18, pinhole{21.0, 11.5, 8.5}, {}};
    return p;
}

inline std::vector<std::string> preset_names() {
    return {"pmd19k", "vga", "mini"};
}

/// The preset called `name`; throws dtof::domain_error listing the known ones.
inline camera_preset preset(std::string_view name) {
    if (name == "pmd19k") return pmd19k();
    if (name == "vga") return vga();
    if (name == "mini") return mini();
    throw domain_error("unknown camera preset \"" + std::string(name) +
                       "\"; known: pmd19k, vga, mini");
}

} // namespace dtof::sim
