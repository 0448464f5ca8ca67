// dtof: design frequency plans, simulate captures, reconstruct velocity and
// depth, fit calibrations, inspect capture and calibration folders (and, with
// the driver library, capture from hardware). Exit status: 0 success, 1 bad
// data, 2 bad usage; every failure prints one line on stderr.
//
// dtof::tool::run is the whole tool; dtof_main.cpp calls it. A program that
// registers its own sensor layouts (or camera backends) and then calls it is
// the dtof tool knowing them (examples/mosaic_tool.cpp).
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "dtof/core/error.hpp"
#include "dtof/core/quantity.hpp"
#include "dtof/sim/presets.hpp"
#include "dtof/sim/rig.hpp"
#include "dtof/sim/scenes.hpp"

#ifdef DTOF_TOOL_HAVE_DRIVERS
#include "hardware.hpp"
#endif

#ifndef DTOF_VERSION
#define DTOF_VERSION "unknown"
#endif

namespace {

/// An option's value as a quantity in `unit` (dtof/core/quantity.hpp),
/// handed on to CLI11 as the number in the bare unit.
CLI::Validator as_quantity(const dtof::quantity_unit& unit) {
    return CLI::Validator(
        [&unit](std::string& value) {
            try {
                char buf[32];
                std::snprintf(buf, sizeof buf, "%.17g", dtof::parse_quantity(value, unit));
                value = buf;
            } catch (const dtof::error& e) {
                return std::string(e.what());
            }
            return std::string();
        },
        "NUMBER [UNIT]", "quantity");
}

/// The options of the simulated rig, the flat target and the sweep (dtof
/// simulate, and dtof capture --camera sim).
void add_rig_options(CLI::App* cmd, dtof::tool::rig_args& rig, dtof::tool::target_args& target,
                     std::string& sweep, const std::string& for_sim) {
    cmd->add_option("--rig", rig.rig,
                    for_sim +
                        "hidden rig physics: ideal (none) or square_ish (nearly square waveforms, "
                        "per-pixel delay and gain; default ideal)")
        ->check(CLI::IsMember(dtof::sim::rig_names()));
    cmd->add_option(
        "--exposure-error", rig.exposure_error,
        for_sim + "relative exposure error eps: the real exposure is T (1 + eps) (default 0)");
    cmd->add_option("--fixed-pattern", rig.fixed_pattern_rad,
                    for_sim +
                        "largest per-pixel delay of the sensor reference [rad of the fundamental] "
                        "(default: ideal 0, square_ish 0.1)");
    cmd->add_option(
        "--gain-spread", rig.gain_spread,
        for_sim + "per-pixel gain 1 + uniform in [-X, X] (default: ideal 0, square_ish 0.02)");
    cmd->add_option("--rig-seed", rig.rig_seed,
                    for_sim +
                        "seed of the fixed pattern (the gain's is the seed + 1; default 101, 202)");
    cmd->add_option("--target-distance", target.distance_m,
                    for_sim +
                        "scenes wall and plane: distance of the flat target along the optical "
                        "axis at t = 0 [m] (default wall 2, plane 1.5)");
    cmd->add_option("--target-speed", target.speed_mps,
                    for_sim + "scene plane: its speed along the optical axis, towards the camera "
                              "positive [m/s; units m/s, km/s, mm/s] (default 0)")
        ->transform(as_quantity(dtof::speed_unit));
    cmd->add_option("--sweep", sweep,
                    "calibration sweep, e.g. phases=8,frequency_offsets_hz=0,4,-4: writes "
                    "OUT/sweep.json and OUT/step_000, OUT/step_001, ... (one capture per step)");
}

} // namespace

int dtof::tool::run(int argc, char** argv) {
    using namespace dtof::tool;
    CLI::App app{"dtof: Doppler time-of-flight imaging (design, simulate, reconstruct, inspect)",
                 "dtof"};
    app.set_version_flag("--version", DTOF_VERSION);
    app.require_subcommand(1);
    app.fallthrough(false);

    // ---- design --------------------------------------------------------------------------------
    design_args design;
    auto* cmd_design =
        app.add_subcommand("design", "the orthogonal frequency plan for a frequency and exposure");
    cmd_design
        ->add_option("--frequency", design.frequency_hz,
                     "illumination frequency [Hz; units Hz, kHz, MHz]")
        ->required()
        ->transform(as_quantity(dtof::frequency_unit));
    cmd_design->add_option("--exposure", design.exposure_s, "exposure time T [s; units s, ms, us]")
        ->required()
        ->transform(as_quantity(dtof::time_unit));
    cmd_design->add_option("--offset", design.offset, "heterodyne offset l - k (default 1)");
    cmd_design->add_option("--electrons", design.electrons,
                           "electrons per bucket for the precision estimate (default 1e5)");
    cmd_design->add_option("--contrast", design.contrast,
                           "modulation contrast for the precision estimate (default 1)");
    cmd_design->add_flag("--json", design.json, "print one JSON object");

    // ---- simulate ------------------------------------------------------------------------------
    simulate_args sim;
    std::string noise = "on";
    double spacing = 0.0, frequency = 0.0, exposure = 0.0;
    bool no_intensity = false;
    auto* cmd_sim = app.add_subcommand(
        "simulate", "render a scene into a capture folder with its ground truth");
    cmd_sim->add_option("--scene", sim.scene, "scene")
        ->required()
        ->check(CLI::IsMember(dtof::sim::scene_names()));
    cmd_sim->add_option("--preset", sim.preset, "camera preset")
        ->required()
        ->check(CLI::IsMember(dtof::sim::preset_names()));
    cmd_sim
        ->add_option("--plan", sim.plan,
                     "subframe plan: three (the paper's) or quadrature (default three)")
        ->check(CLI::IsMember({"three", "quadrature"}));
    cmd_sim->add_option("--layout", sim.layout, "sensor layout (default sequential)")
        ->check(CLI::IsMember(layout_names()));
    cmd_sim->add_option("--noise", noise, "sensor noise on or off (default on)")
        ->check(CLI::IsMember({"on", "off"}));
    cmd_sim->add_option("--seed", sim.seed, "noise seed (default 1)");
    cmd_sim->add_option("--out", sim.out, "capture folder to write")->required();
    cmd_sim->add_option("--supersampling", sim.supersampling, "N x N rays per pixel (default 2)");
    auto* opt_spacing = cmd_sim
                            ->add_option("--spacing", spacing,
                                         "time between exposure slots [s; default the preset's]")
                            ->transform(as_quantity(dtof::time_unit));
    cmd_sim->add_flag("--simultaneous", sim.simultaneous,
                      "every subframe starts at t = 0 (an idealised multi-sensor rig)");
    add_rig_options(cmd_sim, sim.rig, sim.target, sim.sweep, "");
    cmd_sim
        ->add_option("--waveform", sim.waveform,
                     "modulation waveform: sine or square (5 harmonics) (default sine)")
        ->check(CLI::IsMember({"sine", "square"}));
    auto* opt_freq = cmd_sim
                         ->add_option("--frequency", frequency,
                                      "illumination frequency [Hz; default the preset's]")
                         ->transform(as_quantity(dtof::frequency_unit));
    auto* opt_exp =
        cmd_sim->add_option("--exposure", exposure, "exposure time [s; default the preset's]")
            ->transform(as_quantity(dtof::time_unit));
    cmd_sim->add_option("--light-electrons", sim.light_electrons,
                        "light level: A + B electrons per exposure from a white surface at 1 m "
                        "(default the preset's light)");
    cmd_sim->add_flag("--no-falloff", sim.no_falloff,
                      "light every surface as if 1 m from the source (no 1 / d^2): the amplitude "
                      "of a moving object stays constant between subframes");
    cmd_sim->add_option("--full-well", sim.full_well_e,
                        "bucket capacity [electrons]; the ADC gain follows so its top code is "
                        "the full well (default the preset's)");
    cmd_sim->add_option("--adc-bits", sim.adc_bits,
                        "ADC resolution, 8 to 16 bits, over the same range (default the "
                        "preset's)");
    cmd_sim->add_flag("--overwrite", sim.overwrite, "replace an existing capture folder");
    cmd_sim->add_option("--frames", sim.frames,
                        "write a sequence folder of this many frames (frame_0000, ...) and "
                        "sequence.json instead of one capture");
    cmd_sim->add_option("--fps", sim.frames_per_second,
                        "--frames: frames per second; frame n is rendered n / fps later (default "
                        "30)");
    cmd_sim->add_flag("--no-intensity", no_intensity,
                      "do not record A + B (saturation then goes undetected)");

    // ---- reconstruct ---------------------------------------------------------------------------
    reconstruct_args rec;
    auto* cmd_rec = app.add_subcommand("reconstruct",
                                       "velocity, depth and amplitude maps from a capture folder");
    cmd_rec->add_option("capture", rec.capture, "capture folder")->required();
    cmd_rec
        ->add_option("--out", rec.out, "result folder to write (replaces an earlier result folder)")
        ->required();
    cmd_rec
        ->add_option("--estimator", rec.estimator,
                     "auto, ratio, linear, quadrature or fit (default auto)")
        ->check(CLI::IsMember({"auto", "ratio", "linear", "quadrature", "fit"}));
    cmd_rec->add_option("--min-snr", rec.min_snr,
                        "signal below this many noise sigmas is invalid (default 3)");
    cmd_rec
        ->add_option("--max-speed", rec.max_speed_mps,
                     "largest |v| [m/s; units m/s, km/s, mm/s] searched and accepted (default 150)")
        ->transform(as_quantity(dtof::speed_unit));
    cmd_rec->add_option("--threads", rec.threads, "worker threads (default: all cores)");
    cmd_rec->add_flag("--reference-fit", rec.reference_fit,
                      "run the model fit through its reference implementation (the forward "
                      "model at every step, about 100x slower) instead of its tables: the same "
                      "decisions, for checking");
    cmd_rec->add_flag("--align", rec.align,
                      "warp every subframe onto the reference subframe by a dense flow on the "
                      "intensity planes before estimating (lateral motion between subframes)");
    cmd_rec->add_flag("--denoise", rec.denoise,
                      "denoise after estimating: pooled measurements of similar pixels for the "
                      "closed forms, binning non-local means of the velocity map otherwise");
    cmd_rec
        ->add_option("--denoiser", rec.denoiser,
                     "the denoiser --denoise runs: pooled (the closed forms only) or nlm")
        ->check(CLI::IsMember({"pooled", "nlm"}));
    cmd_rec->add_option("--calibration", rec.calibration,
                        "calibration folder (dtof calibrate) to apply; it must belong to the "
                        "capture's sensor, layout and plan");
    cmd_rec->add_option("--velocity-range", rec.velocity_range,
                        "velocity colour range of the pictures (and of a sequence's animation) "
                        "[m/s]: M for -M..M, or LO,HI; write --velocity-range=-2,2 (default: "
                        "from the data, 99th percentile of |v| over valid pixels)");
    cmd_rec->add_option("--depth-range", rec.depth_range,
                        "depth colour range of the pictures [m]: LO,HI (default: the 1st to "
                        "99th percentile over valid pixels)");
    cmd_rec->add_flag("--quiet", rec.quiet, "print nothing on success");

    // ---- calibrate -----------------------------------------------------------------------------
    calibrate_args cal;
    double target_depth = 0.0;
    auto* cmd_cal = app.add_subcommand(
        "calibrate", "fit a calibration from a sweep of captures of a static target");
    cmd_cal->add_option("captures", cal.captures, "the sweep's capture folders")->required();
    auto* opt_depth = cmd_cal
                          ->add_option("--target-depth", target_depth,
                                       "the target's distance along every pixel's ray [m; units "
                                       "m, cm, mm]")
                          ->transform(as_quantity(dtof::length_unit));
    cmd_cal->add_option("--target-depth-map", cal.target_depth_map,
                        "the target's distance per pixel: float32 [height, width] .npy [m]");
    cmd_cal->add_option("--out", cal.out, "calibration folder to write")->required();
    cmd_cal->add_option("--method", cal.method, "rig_model or paper (default rig_model)")
        ->check(CLI::IsMember({"rig_model", "paper"}));
    cmd_cal->add_option("--harmonics", cal.harmonics,
                        "rig_model: correlation harmonics fitted, 1 to 9 (default 5)");
    cmd_cal->add_option("--polynomial-degree", cal.polynomial_degree,
                        "paper: degree of the per-pixel phase polynomial, 1 to 9 (default 5)");
    cmd_cal->add_flag("--overwrite", cal.overwrite, "replace an existing calibration folder");

    // ---- info ----------------------------------------------------------------------------------
    std::string info_dir;
    auto* cmd_info = app.add_subcommand(
        "info", "what a capture or calibration folder holds, and whether it is valid");
    cmd_info->add_option("folder", info_dir, "capture or calibration folder")->required();

    // ---- compare-layouts ----------------------------------------------------------------------
    compare_args cmp;
    double cmp_photons = 0.0, cmp_full_well = 0.0, cmp_exposure = 0.0, cmp_frequency = 0.0,
           cmp_spacing = 0.0;
    auto* cmd_cmp = app.add_subcommand(
        "compare-layouts",
        "one scene through several sensor layouts: errors, validity, ambiguity, resolution, "
        "motion artefacts and capture time side by side");
    cmd_cmp->add_option("--scene", cmp.scene, "scene (default slanted_edge)")
        ->check(CLI::IsMember(dtof::sim::scene_names()));
    cmd_cmp->add_option("--preset", cmp.preset, "camera preset (default mini)")
        ->check(CLI::IsMember(dtof::sim::preset_names()));
    cmd_cmp
        ->add_option("--plan", cmp.plan,
                     "subframe plan: three (the paper's) or quadrature (default three)")
        ->check(CLI::IsMember({"three", "quadrature"}));
    cmd_cmp->add_option("--layouts", cmp.layouts,
                        "comma-separated registered layouts (default "
                        "sequential,checkerboard,dual_sensor)");
    auto* opt_cmp_photons =
        cmd_cmp->add_option("--photons", cmp_photons,
                            "light: photons a pixel collects per exposure from a white surface "
                            "1 m from the source, lit head-on (default the preset's light)");
    auto* opt_cmp_full_well = cmd_cmp->add_option(
        "--full-well", cmp_full_well,
        "bucket capacity [electrons]; the ADC gain follows (default the preset's)");
    auto* opt_cmp_exposure =
        cmd_cmp->add_option("--exposure", cmp_exposure, "exposure time [s; default the preset's]")
            ->transform(as_quantity(dtof::time_unit));
    auto* opt_cmp_frequency = cmd_cmp
                                  ->add_option("--frequency", cmp_frequency,
                                               "illumination frequency [Hz; default the preset's]")
                                  ->transform(as_quantity(dtof::frequency_unit));
    auto* opt_cmp_spacing =
        cmd_cmp
            ->add_option("--spacing", cmp_spacing,
                         "time between exposure slots [s; default the preset's, in exposures]")
            ->transform(as_quantity(dtof::time_unit));
    cmd_cmp->add_flag("--no-falloff", cmp.no_falloff,
                      "light every surface as if 1 m from the source (no 1 / d^2)");
    cmd_cmp->add_option("--seed", cmp.seed, "noise seed (default 1)");
    cmd_cmp->add_option("--supersampling", cmp.supersampling, "N x N rays per pixel (default 2)");
    cmd_cmp
        ->add_option("--estimator", cmp.estimator,
                     "auto, ratio, linear, quadrature or fit (default auto)")
        ->check(CLI::IsMember({"auto", "ratio", "linear", "quadrature", "fit"}));
    cmd_cmp
        ->add_option("--max-speed", cmp.max_speed_mps,
                     "largest |v| [m/s; units m/s, km/s, mm/s] searched and accepted (default 150)")
        ->transform(as_quantity(dtof::speed_unit));
    cmd_cmp->add_option("--min-snr", cmp.min_snr,
                        "signal below this many noise sigmas is invalid (default 3)");
    cmd_cmp->add_option("--threads", cmp.threads, "worker threads (default: all cores)");
    cmd_cmp
        ->add_option("--out", cmp.out,
                     "folder to write comparison.json, comparison.csv and sheet.png into "
                     "(replaces an earlier comparison folder)")
        ->required();

#ifdef DTOF_TOOL_HAVE_DRIVERS
    // ---- hardware (the driver library)
    // -----------------------------------------------------------
    auto* cmd_devices =
        app.add_subcommand("devices", "list the supported signal generators and cameras on USB");
    capture_args cap;
    std::string cap_noise = "on", cap_out;
    auto* cmd_capture = app.add_subcommand(
        "capture", "capture from a generator and a camera into a capture folder");
    cmd_capture->add_option("--generator", cap.generator,
                            "emulated[:" + dtof::drivers::dialect_names("|", "|") +
                                "], usb, or usb:VID:PID (default emulated)");
    cmd_capture->add_option("--camera", cap.camera,
                            "sim, replay:DIR, or usb:DESCRIPTOR (default sim)");
    cmd_capture->add_option("--plan", cap.plan,
                            "F,T[,offset], e.g. 30MHz,1.5ms (default 30MHz,1.5ms)");
    cmd_capture->add_option("--layout", cap.layout, "sensor layout (default sequential)")
        ->check(CLI::IsMember(layout_names()));
    cmd_capture->add_option("--out", cap_out, "capture folder to write")->required();
    cmd_capture->add_flag("--overwrite", cap.overwrite, "replace an existing capture folder");
    cmd_capture->add_option("--frames", cap.frames,
                            "record a sequence folder of this many captures (frame_0000, ...) "
                            "and sequence.json, timed by the host clock");
    cmd_capture->add_option("--scene", cap.scene, "--camera sim: scene (default target)")
        ->check(CLI::IsMember(dtof::sim::scene_names()));
    cmd_capture->add_option("--preset", cap.preset, "--camera sim: camera preset (default pmd19k)")
        ->check(CLI::IsMember(dtof::sim::preset_names()));
    cmd_capture
        ->add_option("--noise", cap_noise, "--camera sim: sensor noise on or off (default on)")
        ->check(CLI::IsMember({"on", "off"}));
    cmd_capture->add_option("--seed", cap.seed, "--camera sim: noise seed (default 1)");
    add_rig_options(cmd_capture, cap.rig, cap.target, cap.sweep, "--camera sim: ");
#endif

    const std::string prefix = "dtof";
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e); // --help, --version
        std::string where = prefix;
        for (const auto* sub : app.get_subcommands())
            where += " " + sub->get_name();
        std::cerr << where << ": " << one_line(e.what()) << " (see " << where << " --help)\n";
        return 2;
    }

    std::string where = prefix;
    try {
        if (cmd_design->parsed()) {
            where += " design";
            return run_design(design, std::cout);
        }
        if (cmd_sim->parsed()) {
            where += " simulate";
            sim.noise = noise == "on";
            sim.intensity = !no_intensity;
            if (opt_spacing->count()) sim.spacing_s = spacing;
            if (opt_freq->count()) sim.frequency_hz = frequency;
            if (opt_exp->count()) sim.exposure_s = exposure;
            return run_simulate(sim, std::cout, std::cerr);
        }
        if (cmd_rec->parsed()) {
            where += " reconstruct";
            return run_reconstruct(rec, std::cout, std::cerr);
        }
        if (cmd_cal->parsed()) {
            where += " calibrate";
            if (opt_depth->count()) cal.target_depth_m = target_depth;
            return run_calibrate(cal, std::cout, std::cerr);
        }
        if (cmd_info->parsed()) {
            where += " info";
            return run_info(info_dir, std::cout, std::cerr);
        }
        if (cmd_cmp->parsed()) {
            where += " compare-layouts";
            if (opt_cmp_photons->count()) cmp.photons = cmp_photons;
            if (opt_cmp_full_well->count()) cmp.full_well_e = cmp_full_well;
            if (opt_cmp_exposure->count()) cmp.exposure_s = cmp_exposure;
            if (opt_cmp_frequency->count()) cmp.frequency_hz = cmp_frequency;
            if (opt_cmp_spacing->count()) cmp.spacing_s = cmp_spacing;
            return run_compare(cmp, std::cout, std::cerr);
        }
#ifdef DTOF_TOOL_HAVE_DRIVERS
        if (cmd_devices->parsed()) {
            where += " devices";
            return run_devices(std::cout, std::cerr);
        }
        if (cmd_capture->parsed()) {
            where += " capture";
            cap.noise = cap_noise == "on";
            cap.out = cap_out;
            return run_capture(cap, std::cout, std::cerr);
        }
#endif
    } catch (const usage_error& e) {
        std::cerr << where << ": " << one_line(e.what()) << '\n';
        return 2;
    } catch (const dtof::error& e) {
        std::cerr << where << ": " << one_line(e.what()) << '\n';
        return 1;
    } catch (const std::exception& e) {
        std::cerr << where << ": " << one_line(e.what()) << '\n';
        return 1;
    }
    std::cerr << prefix << ": no command (see dtof --help)\n";
    return 2;
}
