#pragma once
// The capture sequencer: for a frequency plan, a list of subframes and a
// layout, it programs the generator(s) per exposure, syncs the phase, waits
// a bounded settle time, triggers the camera(s), reads the frames and
// assembles a dtof::capture in memory with a log of how it was taken; the
// caller writes it (capture_folder.hpp writes it as a capture folder with
// dtof::io, only once complete).
//
// Exposures. The layout (looked up by name in dtof::layout_registry::global(),
// built-in or registered by the program) arranges the subframes: its
// arrange() (dtof/layout/arrangement.hpp) gives every subframe an exposure
// slot, the sensor it is measured on and the sensor modulation input that
// drives its reference. Subframes of one slot are one exposure (checkerboard:
// the even and odd sites of a plane through two inputs; dual_sensor: a
// subframe of sensor 0 and one of sensor 1 on two cameras; a 2x2 mosaic:
// four cells of a plane through four inputs), slots one after another. A
// layout without arrange() cannot be sequenced.
//
// Time. Before every exposure the generator is reprogrammed and its phase
// sync restarts all channels at their programmed phases, so each exposure
// has its own phase origin and starts `tau` after it: the settle time,
// rounded up to a multiple of T / |l - k| so that the heterodyne beat
// completes whole cycles before the exposure (the closed-form ratio needs
// that; see dtof/sim/plans.hpp). The capture's common time axis places
// exposure i at start_s = tau + n_i T, with n_i T the time since the first
// sync rounded to whole exposures: shifting an exposure by whole multiples
// of T changes no signal phase (f T is an integer for every channel), so the
// signal model is exact while the scene is evaluated at nearly the right
// time. A sensor frequency off the plan (a calibration sweep) does not make
// whole periods per exposure, so each restart would move its phase on the
// common axis: the sequencer programs the phase ahead by that amount (a
// simulated clock, where it is known in advance) or records the phase the
// signal had on the axis (the host clock), so that a subframe's phase_rad
// always describes cos(2 pi f t + psi) on the common axis. The rounding and
// the host's timing jitter are the limits of a
// software-timed rig; the exact host times are kept in meta.json under
// "acquisition".
#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <dtof/core/capture.hpp>
#include <dtof/core/plan.hpp>
#include <dtof/layout/arrangement.hpp>

#include "camera.hpp"
#include "signal_generator.hpp"

namespace dtof::drivers {

/// Where one signal goes: generator index in the rig, channel, level.
struct output_route {
    std::size_t generator = 0;
    int channel = 1;
    double amplitude_vpp = 1.0;
    double offset_v = 0.0;
};

struct sequencer_config {
    output_route illumination{0, 1, 1.0, 0.0};
    /// Sensor modulation inputs, indexed by the layout's placement input:
    /// [0] sensor 0 (checkerboard even sites), [1] the second input
    /// (checkerboard odd sites, or sensor 1); a layout that drives more
    /// subframes at once (a 2x2 mosaic: four) needs a route for each.
    std::vector<output_route> sensor_inputs{{0, 2, 1.0, 0.0}, {1, 2, 1.0, 0.0}};
    std::chrono::microseconds settle{3000};        ///< wait after the phase sync
    std::chrono::milliseconds max_settle{10000};   ///< bound on `settle`
    std::chrono::milliseconds frame_timeout{2000}; ///< per frame
    /// Round tau up to a multiple of T / |l - k|.
    bool align_to_beat = true;
    /// Simulated rigs: no real waiting; exposure i is taken to follow the
    /// first by i * this spacing [s]. Unset: the host clock.
    std::optional<double> simulated_spacing_s;
    std::vector<harmonic> illumination_harmonics{{1.0, 0.0}};
    std::vector<harmonic> sensor_harmonics{{1.0, 0.0}};
    /// A calibration sweep's frequency offsets: the sensor channels may run at
    /// frequencies that do not make whole periods per exposure (the plan's
    /// orthogonality broken on purpose); their read-back is checked against
    /// the frequency set. The illumination must still make whole periods.
    bool off_plan_sensor_frequencies = false;
    std::optional<pinhole> camera_intrinsics;
    /// A layout with a second sensor (dual_sensor): sensor-1 -> sensor-0
    /// pixel map (identity if unset).
    std::optional<affine2> registration;
};

/// The instruments of one capture; cameras[s] is sensor s.
struct capture_rig {
    std::vector<signal_generator*> generators;
    std::vector<camera*> cameras;
};

/// How the capture was taken (kept under "acquisition" in meta.json).
struct acquisition_log {
    std::vector<std::string> generators; ///< "Keysight Technologies 33622A on ..."
    std::vector<std::string> cameras;
    double tau_s = 0.0;               ///< start after each exposure's phase sync [s]
    std::vector<double> host_sync_s;  ///< each exposure's sync after the first [s]
    std::vector<double> host_start_s; ///< each exposure's start as its camera measured it [s]
};

struct acquired_capture {
    capture cap;
    acquisition_log log;
};

/// Where the layout places each subframe of the list: the placement of the
/// layout's arrange(subframes.size()) with the subframe's plane, pixels,
/// sensor and layout parameters (any order), which gives its exposure slot
/// and sensor input. Throws sequence_error for a layout that is not
/// registered (naming the known ones), one without arrange(), a count it
/// cannot hold, or a subframe it does not place there.
std::vector<placement> subframe_placements(const std::vector<subframe>& subframes,
                                           const std::string& layout);

/// The exposures of a subframe list: indices into `subframes`, one group per
/// exposure slot of the layout (subframe_placements), slots in order.
std::vector<std::vector<int>> exposure_groups(const std::vector<subframe>& subframes,
                                              const std::string& layout);

/// The paper's three subframes (heterodyne psi = 0, homodyne psi = 0,
/// homodyne psi = pi/2) placed as the layout's arrange(3) places them: one
/// plane each (sequential); pairs on the even and odd sites of a plane
/// (checkerboard); or on sensor 0 and sensor 1 (dual_sensor); cells 0..2 of
/// a 2x2 mosaic. Throws sequence_error for a layout that is not registered
/// (naming the known ones), has no arrange() or cannot hold three.
std::vector<subframe> default_subframes(const frequency_plan& plan, const std::string& layout);

/// Runs the sequence; nothing is written. Throws on any device or camera
/// error (device_lost, timeout_error, instrument_error, camera_error, ...) and
/// sequence_error for a configuration it cannot run.
acquired_capture acquire(const frequency_plan& plan, const std::vector<subframe>& subframes,
                         const std::string& layout, const sequencer_config& config,
                         capture_rig& rig);

} // namespace dtof::drivers
