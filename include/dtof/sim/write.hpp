#pragma once
// Writing a simulation: the capture folder with its ground truth, all or
// nothing. meta.json holds what a real rig's user knows (docs/capture-format.md):
// the programmed frequencies, phases and timing, the nominal harmonics, the
// exposure as programmed, and the documented noise keys. What only the
// simulator knows goes into truth files beside it:
//   truth_velocity.npy, truth_depth.npy, truth_amplitude.npy   the scene
//   truth_rig.json              the rig's hidden physics (rig.hpp) and the
//                               simulated device (sensor and light)
//   truth_fixed_pattern_rad.npy delta_p of every pixel, float32 [H, W]
//   truth_gain.npy              the gain of every pixel, float32 [H, W]
// Needs dtof::io (nlohmann-json).
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../io/capture.hpp"
#include "render.hpp"

namespace dtof::sim {

inline constexpr const char* truth_rig_file = "truth_rig.json";
inline constexpr const char* truth_fixed_pattern_file = "truth_fixed_pattern_rad.npy";
inline constexpr const char* truth_gain_file = "truth_gain.npy";

/// The simulator's truth is already the capture folder's truth type.
inline const io::capture_truth& to_io_truth(const ground_truth& g) {
    return g;
}

/// The simulated device (sensor and light), as written into truth_rig.json.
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
                   {"demodulation_contrast", s.demodulation_contrast}};
    j["light"] = {{"photons_per_s_at_1m", l.photons_per_s_at_1m},
                  {"ambient_photons_per_s", l.ambient_photons_per_s},
                  {"modulation_depth", l.modulation_depth},
                  {"source_m", {dev.camera.source.x, dev.camera.source.y, dev.camera.source.z}}};
    return j;
}

namespace detail {
inline nlohmann::json harmonics_json(const std::vector<harmonic>& h) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& c : h)
        a.push_back({c.amplitude, c.phase_rad});
    return a;
}
} // namespace detail

/// truth_rig.json of a capture `meta` rendered by `dev`: the harmonics the
/// renderer used (the rig's, or the nominal ones where the rig has none),
/// the exposure error, the fixed pattern's maximum and seed, the gain's
/// spread and seed, and the device.
inline nlohmann::json describe_rig(const device& dev, const capture_meta& meta) {
    const rig& r = dev.hidden;
    nlohmann::json j;
    j["format"] = "dtof-truth-rig";
    j["version"] = 1;
    j["illumination_harmonics"] = detail::harmonics_json(
        r.illumination_harmonics.empty() ? meta.illumination_harmonics : r.illumination_harmonics);
    j["sensor_harmonics"] = detail::harmonics_json(
        r.sensor_harmonics.empty() ? meta.sensor_harmonics : r.sensor_harmonics);
    j["exposure_error"] = r.exposure_error;
    j["fixed_pattern"] = {{"max_rad", r.fixed_pattern_max_rad},
                          {"seed", r.fixed_pattern_seed},
                          {"file", truth_fixed_pattern_file},
                          {"meaning",
                           "the pixel reads its phase delta_p late: its sensor reference is "
                           "f_j(t + tau_p), tau_p = delta_p / (2 pi illumination_hz)"}};
    j["gain"] = {{"spread", r.gain_spread}, {"seed", r.gain_seed}, {"file", truth_gain_file}};
    j["device"] = describe_device(dev);
    return j;
}

/// Writes truth_rig.json, truth_fixed_pattern_rad.npy and truth_gain.npy of
/// a capture `meta` rendered by `dev` into `folder` (durably: a staging folder).
inline void write_rig_truth(const std::filesystem::path& folder, const device& dev,
                            const capture_meta& meta) {
    const std::string rig_text = describe_rig(dev, meta).dump(2) + "\n";
    const auto delay = fixed_pattern_map(dev.hidden, meta.width, meta.height);
    const auto gain = gain_map(dev.hidden, meta.width, meta.height);
    const std::vector<std::size_t> hw{static_cast<std::size_t>(meta.height),
                                      static_cast<std::size_t>(meta.width)};
    io::write_file(folder / truth_rig_file, {rig_text}, true);
    io::detail::write_npy_file(folder / truth_fixed_pattern_file, hw,
                               std::span<const float>(delay.pixels), true);
    io::detail::write_npy_file(folder / truth_gain_file, hw, std::span<const float>(gain.pixels),
                               true);
}

/// Writes the capture and its truth into `dir` atomically; `extra` keys are
/// merged into meta.json (keep hidden physics out of them).
inline void write_simulation(const std::filesystem::path& dir, const simulation& sim,
                             const device& dev, bool overwrite = false,
                             const nlohmann::json& extra = nlohmann::json::object()) {
    nlohmann::json keys = nlohmann::json::object();
    if (extra.is_object())
        for (auto it = extra.begin(); it != extra.end(); ++it)
            keys[it.key()] = it.value();
    io::write_capture(
        dir, sim.cap, &sim.truth, overwrite, keys,
        [&](const std::filesystem::path& staging) { write_rig_truth(staging, dev, sim.cap.meta); });
}

} // namespace dtof::sim
