#pragma once
// Writing a simulation: the capture folder with its ground truth
// (truth_velocity.npy, truth_depth.npy, truth_amplitude.npy), all or nothing.
// meta.json also gets a "sensor" and a "light" object describing the
// simulated device (keys outside the capture format, which readers keep and
// nothing reads: the noise a reconstruction uses is in the documented keys
// read_noise_e, adc_step_e, dark_current_e_per_s, full_well_e, noise_free).
// Needs dtof::io (nlohmann-json).
#include <filesystem>

#include <nlohmann/json.hpp>

#include "../io/capture.hpp"
#include "render.hpp"

namespace dtof::sim {

/// The simulator's truth is already the capture folder's truth type.
inline const io::capture_truth& to_io_truth(const ground_truth& g) {
    return g;
}

/// The device as meta.json keys outside the format.
inline nlohmann::json describe_device(const device& dev) {
    const auto& s = dev.sensor;
    const auto& l = dev.light;
    nlohmann::json j;
    j["sensor"] = {{"quantum_efficiency", s.quantum_efficiency},
                   {"full_well_e", s.full_well_e},
                   {"dark_current_e_per_s", s.dark_current_e_per_s},
                   {"read_noise_e", s.read_noise_e},
                   {"adc_step_e", s.gain_e_per_dn},
                   {"adc_bits", s.adc_bits},
                   {"demodulation_contrast", s.demodulation_contrast},
                   {"exposure_error", s.exposure_error}};
    j["light"] = {{"photons_per_s_at_1m", l.photons_per_s_at_1m},
                  {"ambient_photons_per_s", l.ambient_photons_per_s},
                  {"modulation_depth", l.modulation_depth},
                  {"source_m", {dev.camera.source.x, dev.camera.source.y, dev.camera.source.z}}};
    return j;
}

/// Writes the capture and its truth into `dir` atomically; `extra` keys are
/// merged into meta.json after the device description.
inline void write_simulation(const std::filesystem::path& dir, const simulation& sim,
                             const device& dev, bool overwrite = false,
                             const nlohmann::json& extra = nlohmann::json::object()) {
    nlohmann::json keys = describe_device(dev);
    if (extra.is_object())
        for (auto it = extra.begin(); it != extra.end(); ++it)
            keys[it.key()] = it.value();
    io::write_capture(dir, sim.cap, &sim.truth, overwrite, keys);
}

} // namespace dtof::sim
