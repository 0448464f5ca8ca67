#pragma once
// Connects the simulated camera to the simulator (dtof/sim): every exposure
// is rendered by dtof::sim::render for the exposure's subframes alone, on
// the capture's time axis (the scene moves between exposures), and the
// plane of the camera's sensor is returned. Part of dtof::sim_camera (with
// simulated_camera.hpp), so that dtof::drivers does not depend on the
// simulator.
#include <optional>
#include <string>
#include <vector>

#include <dtof/sim/render.hpp>

#include "simulated_camera.hpp"

namespace dtof::drivers {

struct simulator_setup {
    sim::scene scene;
    /// The camera, sensor and light, and in device.hidden the rig's hidden
    /// physics (dtof/sim/rig.hpp): its fixed pattern and gain depend on the
    /// rig alone, so they are the same in every exposure and every capture.
    sim::device device;
    double illumination_hz = 0.0;
    /// Any layout registered in dtof::layout_registry::global().
    std::string layout = "sequential";
    sim::render_options options; ///< options.seed is advanced by one per exposure
    std::vector<harmonic> illumination_harmonics{{1.0, 0.0}};
    std::vector<harmonic> sensor_harmonics{{1.0, 0.0}};
    /// A subframe on a second sensor (dual_sensor): sensor-1 -> sensor-0 map
    /// (identity if unset).
    std::optional<affine2> registration;
};

/// A renderer that renders every exposure with dtof::sim::render for the
/// exposure's subframes alone, through the layout named setup.layout in
/// dtof::layout_registry::global() (built-in or registered by the program;
/// camera_error, naming the known ones, for another), and returns the plane
/// of the camera's sensor.
exposure_renderer simulator_renderer(simulator_setup setup);

} // namespace dtof::drivers
