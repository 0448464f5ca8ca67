#pragma once
// Connects the simulated camera to the simulator (dtof/sim): every exposure
// is rendered by dtof::sim::render for the exposure's subframes alone, on
// the capture's time axis (the scene moves between exposures), and the
// plane of the camera's sensor is returned. Header-only: only code that
// includes it compiles the simulator (run_capture does, for --camera sim,
// when the simulator's headers are present).
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <dtof/layout/checkerboard.hpp>
#include <dtof/layout/dual_sensor.hpp>
#include <dtof/layout/sequential.hpp>
#include <dtof/sim/render.hpp>

#include "errors.hpp"
#include "simulated_camera.hpp"

namespace dtof::drivers {

struct simulator_setup {
    sim::scene scene;
    sim::device device;
    double illumination_hz = 0.0;
    std::string layout = "sequential";
    sim::render_options options; ///< options.seed is advanced by one per exposure
    std::vector<harmonic> illumination_harmonics{{1.0, 0.0}};
    std::vector<harmonic> sensor_harmonics{{1.0, 0.0}};
    std::optional<affine2> registration; ///< dual_sensor (identity if unset)
};

inline exposure_renderer simulator_renderer(simulator_setup setup) {
    auto state = std::make_shared<std::pair<simulator_setup, std::uint64_t>>(std::move(setup), 0);
    return [state](std::span<const subframe> subframes, double exposure_s, int sensor) {
        const simulator_setup& s = state->first;
        capture_meta meta;
        meta.width = s.device.camera.width;
        meta.height = s.device.camera.height;
        meta.exposure_s = exposure_s;
        meta.illumination_hz = s.illumination_hz;
        meta.illumination_harmonics = s.illumination_harmonics;
        meta.sensor_harmonics = s.sensor_harmonics;
        meta.layout = s.layout;
        // The exposure's subframes alone, their planes numbered from 0.
        std::map<int, int> renumber;
        for (const auto& sf : subframes)
            renumber.emplace(sf.plane, static_cast<int>(renumber.size()));
        int wanted = -1;
        for (auto sf : subframes) {
            sf.plane = renumber[sf.plane];
            if (sf.sensor == sensor && wanted < 0) wanted = sf.plane;
            meta.subframes.push_back(sf);
        }
        if (wanted < 0)
            throw camera_error(camera_error::kind::bad_frame,
                               "simulator renderer: no subframe of this exposure is on sensor " +
                                   std::to_string(sensor));
        meta.reference_time_s = meta.subframes.front().start_s;
        if (s.layout == "dual_sensor") meta.registration = s.registration.value_or(affine2{});
        sim::render_options opt = s.options;
        opt.seed = s.options.seed + state->second++;
        opt.progress = {};
        sim::simulation out;
        if (s.layout == "sequential")
            out = sim::render(s.scene, s.device, meta, sequential{}, opt);
        else if (s.layout == "checkerboard")
            out = sim::render(s.scene, s.device, meta, checkerboard{}, opt);
        else if (s.layout == "dual_sensor")
            out = sim::render(s.scene, s.device, meta, dual_sensor{}, opt);
        else
            throw camera_error(camera_error::kind::bad_descriptor,
                               "simulator renderer: layout \"" + s.layout +
                                   "\" is not built in; pass a renderer for it");
        const std::size_t n = static_cast<std::size_t>(meta.width) * meta.height;
        rendered_plane p;
        const float* d = out.cap.raw.plane(wanted);
        p.difference_e.assign(d, d + n);
        if (!out.cap.intensity.pixels.empty()) {
            const float* i = out.cap.intensity.plane(wanted);
            p.intensity_e.assign(i, i + n);
        }
        return p;
    };
}

} // namespace dtof::drivers
