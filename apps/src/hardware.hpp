#pragma once
// The hardware subcommands of the dtof tool, on the driver library
// (dtof::drivers) and the simulated camera (dtof::sim_camera):
//   dtof devices   -> run_devices
//   dtof capture   -> run_capture
// Exit status: 0 success, 1 bad data or device, 2 bad usage.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <dtof/core/capture.hpp>
#include <dtof/core/plan.hpp>
#include <dtof/drivers/capture_sequencer.hpp>
#include <dtof/drivers/dialect_registry.hpp>
#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/simulated_camera.hpp>

#include "commands.hpp"

namespace dtof::tool {

/// Lists the USB devices that are supported generators, other instruments
/// (marked as not usable as generators) or cameras (PMD 1C28), with serial
/// number and bus path for --generator / --camera, or says plainly that none
/// was found and why (no USB bus, no permission). Returns 0 also when nothing
/// is found.
int run_devices(std::ostream& out, std::ostream& err);

struct capture_args {
    /// "emulated" or "emulated:NAME" (a dialect of dialect_registry.hpp:
    /// keysight, rigol, siglent); "usb" (every supported
    /// generator found, in bus order); "usb:VID:PID" (hexadecimal, e.g.
    /// usb:0957:2807); or serial numbers / bus paths, one per generator
    /// needed, separated by ',' ("MY53000001" or "usb:1-2.3,1-4").
    std::string generator = "emulated";
    /// "sim"; "replay:DIR" (a capture folder); "usb:DESCRIPTOR" (see
    /// parse_camera_descriptor; two descriptors separated by ';' for
    /// dual_sensor, told apart by serial=SERIAL or path=BUS-PATH keys).
    std::string camera = "sim";
    /// "F,T[,offset]": illumination frequency (Hz, kHz, MHz, GHz), exposure
    /// (s, ms, us, ns), heterodyne offset l - k (default 1): "30MHz,1.5ms".
    std::string plan = "30MHz,1.5ms";
    std::string layout = "sequential";
    std::filesystem::path out;
    bool overwrite = false;
    /// --camera sim: scene and camera preset of the simulator, noise and seed.
    std::string scene = "target";
    std::string preset = "pmd19k";
    bool noise = true;
    std::uint64_t seed = 1;
    /// --camera sim: the rig's hidden physics and the flat target (as dtof simulate).
    rig_args rig;
    target_args target;
    /// A calibration sweep (calibrate/sweep.hpp): every step programs the
    /// sensor channels with the step's phase and frequency offsets and writes
    /// OUT/step_NNN (OUT/sweep.json lists them). Empty: one capture.
    std::string sweep;
    /// --frames N: a sequence folder of N captures, one after the other
    /// (capture-format.md, "Sequences"); 0: one capture.
    std::size_t frames = 0;
    /// The subframes; unset: default_subframes(plan, layout).
    std::optional<std::vector<subframe>> subframes;
    /// Sequencer settings; unset: defaults chosen for the rig (a simulated or
    /// replayed camera runs on a simulated clock with 2 T between exposures
    /// and no settle time, like the simulator's presets).
    std::optional<drivers::sequencer_config> sequencer;
    /// --camera sim: a renderer to use instead of the built-in simulator.
    drivers::exposure_renderer renderer;
    /// --generator emulated: faults to inject (tests, demonstrations).
    drivers::emulator_faults faults;
};

/// Parses "30MHz,1.5ms[,offset]" into a plan (make_plan); throws dtof::plan_error
/// or dtof::domain_error naming the bad part.
frequency_plan parse_plan_text(const std::string& text);

/// Runs a capture and writes its folder; messages go to `out`, errors to `err`.
int run_capture(const capture_args& args, std::ostream& out, std::ostream& err);

} // namespace dtof::tool
