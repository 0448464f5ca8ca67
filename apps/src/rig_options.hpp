#pragma once
// What `dtof simulate` and `dtof capture --camera sim` share: the simulated
// rig's hidden physics (--rig, --fixed-pattern, --gain-spread,
// --exposure-error, --rig-seed), the flat target (--target-distance,
// --target-speed), and the folder of a sweep (--sweep): OUT/sweep.json and
// one capture folder OUT/step_000, OUT/step_001, ... per step, written whole
// or not at all.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dtof/calibrate/sweep.hpp"
#include "dtof/core/constants.hpp"
#include "dtof/io/atomic_folder.hpp"
#include "dtof/io/file.hpp"
#include "dtof/sim/rig.hpp"
#include "dtof/sim/scenes.hpp"

namespace dtof::tool {

/// The rig; throws usage_error naming the option.
inline sim::rig make_rig(const rig_args& a) {
    sim::rig r;
    try {
        r = sim::rig_preset(a.rig);
    } catch (const domain_error& e) {
        throw usage_error(std::string("--rig: ") + e.what());
    }
    if (!(std::fabs(a.exposure_error) < 0.1))
        throw usage_error("--exposure-error must be a small relative error (|eps| < 0.1), got " +
                          std::to_string(a.exposure_error));
    r.exposure_error = a.exposure_error;
    if (a.fixed_pattern_rad) {
        if (!(*a.fixed_pattern_rad >= 0.0) || !(*a.fixed_pattern_rad <= pi))
            throw usage_error("--fixed-pattern must be a largest delay of 0 to pi rad, got " +
                              std::to_string(*a.fixed_pattern_rad));
        r.fixed_pattern_max_rad = *a.fixed_pattern_rad;
    }
    if (a.gain_spread) {
        if (!(*a.gain_spread >= 0.0) || !(*a.gain_spread < 1.0))
            throw usage_error("--gain-spread must be in [0, 1), got " +
                              std::to_string(*a.gain_spread));
        r.gain_spread = *a.gain_spread;
    }
    if (a.rig_seed) {
        r.fixed_pattern_seed = *a.rig_seed;
        r.gain_seed = *a.rig_seed + 1;
    }
    return r;
}

/// The scene, with its flat target placed; throws usage_error.
inline sim::scene make_target_scene(const std::string& name, const target_args& t) {
    try {
        return sim::make_scene(name, sim::target_settings{t.distance_m, t.speed_mps});
    } catch (const domain_error& e) {
        throw usage_error(std::string(t.distance_m || t.speed_mps
                                          ? "--target-distance/--target-speed: "
                                          : "--scene: ") +
                          e.what());
    }
}

/// The parsed sweep; throws usage_error.
inline std::vector<sweep_step> sweep_steps(const std::string& text, sweep_spec* spec = nullptr) {
    try {
        const sweep_spec s = parse_sweep_spec(text);
        if (spec) *spec = s;
        return s.steps();
    } catch (const domain_error& e) {
        throw usage_error(std::string("--sweep: ") + e.what());
    }
}

/// "step_000", "step_001", ...: three digits, more when the sweep needs them.
inline std::string step_folder_name(std::size_t index, std::size_t count) {
    std::size_t digits = 3;
    for (std::size_t c = 1000; c < count; c *= 10)
        ++digits;
    std::string n = std::to_string(index);
    return "step_" + std::string(digits > n.size() ? digits - n.size() : 0, '0') + n;
}

/// The "sweep_step" key of a step's meta.json: what was programmed.
inline nlohmann::json sweep_step_json(std::size_t index, const sweep_step& s) {
    return {{"index", index},
            {"phase_offset_rad", s.phase_offset_rad},
            {"frequency_offset_hz", s.frequency_offset_hz}};
}

/// Writes OUT/sweep.json and calls write_step(i, folder) for every step with
/// the step's folder inside a staging folder (write it as a capture folder);
/// then moves the whole sweep to `out`. An existing `out` is replaced only
/// with `overwrite` and only if it is a sweep folder (has sweep.json) or empty.
inline void write_sweep_folder(
    const std::filesystem::path& out, bool overwrite, const std::string& spec_text,
    const std::vector<sweep_step>& steps,
    const std::function<void(std::size_t, const std::filesystem::path&)>& write_step) {
    nlohmann::json doc;
    doc["format"] = "dtof-sweep";
    doc["version"] = 1;
    doc["spec"] = spec_text;
    doc["order"] = "frequency-major";
    doc["steps"] = nlohmann::json::array();
    for (std::size_t i = 0; i < steps.size(); ++i) {
        nlohmann::json s = sweep_step_json(i, steps[i]);
        s["folder"] = step_folder_name(i, steps.size());
        doc["steps"].push_back(s);
    }
    const std::string text = doc.dump(2) + "\n";
    io::write_folder_atomically(out,
                                [&](const std::filesystem::path& staging) {
                                    io::write_file(staging / "sweep.json", {text}, true);
                                    for (std::size_t i = 0; i < steps.size(); ++i)
                                        write_step(i, staging / step_folder_name(i, steps.size()));
                                },
                                {overwrite, "sweep.json", "sweep"});
}

} // namespace dtof::tool
