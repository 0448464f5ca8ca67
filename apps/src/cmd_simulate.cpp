// dtof simulate: render a named scene with a camera preset into a capture
// folder, with its ground truth; with --sweep, one capture folder per step
// of a calibration sweep (rig_options.hpp); with --frames, a sequence folder
// (dtof/sim/sequence.hpp).
#include <cmath>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/sim/sequence.hpp"
#include "dtof/sim/sim.hpp"
#include "dtof/sim/write.hpp"
#include "progress.hpp"
#include "rig_options.hpp"

namespace dtof::tool {

std::vector<std::string> layout_names() {
    return layout_registry::global().names();
}

int run_simulate(const simulate_args& a, std::ostream& out, std::ostream& err) {
    if (a.supersampling < 1 || a.supersampling > 16)
        throw usage_error("--supersampling must be 1 to 16 rays per pixel side, got " +
                          std::to_string(a.supersampling));
    if (a.frames > 0 && !a.sweep.empty())
        throw usage_error("--frames and --sweep: give one of them (a sequence or a sweep)");
    if (!(a.frames_per_second > 0) || !std::isfinite(a.frames_per_second))
        throw usage_error("--fps must be a positive number of frames per second, got " +
                          std::to_string(a.frames_per_second));
    if (a.spacing_s && !(*a.spacing_s > 0))
        throw usage_error("--spacing must be a positive number of seconds, got " +
                          std::to_string(*a.spacing_s));

    sim::camera_preset preset;
    sim::scene scene;
    sim::plan_kind plan_kind{};
    try {
        preset = sim::preset(a.preset);
        plan_kind = sim::plan_kind_of(a.plan);
    } catch (const domain_error& e) {
        throw usage_error(e.what());
    }
    scene = make_target_scene(a.scene, a.target);
    const sim::rig rig = make_rig(a.rig);
    std::vector<sweep_step> steps{sweep_step{}};
    if (!a.sweep.empty()) steps = sweep_steps(a.sweep);
    const double frequency = a.frequency_hz.value_or(preset.frequency_hz);
    const double exposure = a.exposure_s.value_or(preset.exposure_s);
    frequency_plan plan;
    try {
        plan = make_plan(frequency, exposure);
    } catch (const plan_error& e) {
        throw usage_error(e.what());
    }
    sim::device dev{preset.camera, preset.sensor, preset.light, rig};
    dev.light.inverse_square_falloff = !a.no_falloff;
    try {
        if (a.adc_bits) {
            if (*a.adc_bits < 8 || *a.adc_bits > 16)
                throw usage_error("--adc-bits must be 8 to 16, got " + std::to_string(*a.adc_bits));
            // keep the ADC's range: the same top code in electrons
            const double top = dev.sensor.capacity_e();
            dev.sensor.adc_bits = *a.adc_bits;
            dev.sensor.gain_e_per_dn = top / (std::ldexp(1.0, *a.adc_bits) - 1.0);
        }
        if (a.full_well_e) sim::set_full_well(dev.sensor, *a.full_well_e);
        if (a.light_electrons)
            sim::set_light_electrons(dev.light, dev.sensor, *a.light_electrons, plan.exposure_s());
    } catch (const domain_error& e) {
        throw usage_error(e.what());
    }

    sim::meta_request request;
    request.plan = plan;
    request.subframes = plan_kind;
    request.layout = a.layout;
    request.width = dev.camera.width;
    request.height = dev.camera.height;
    // keep the preset's spacing in exposures when the exposure is changed
    request.timing.spacing_s =
        a.spacing_s.value_or(preset.subframe_spacing_s * plan.exposure_s() / preset.exposure_s);
    request.timing.simultaneous = a.simultaneous;
    request.camera = dev.camera.intrinsics;
    if (a.waveform == "square") {
        const auto sq = to_series(square_wave<5>());
        request.illumination_harmonics = sq.coefficients;
        request.sensor_harmonics = sq.coefficients;
    } else if (a.waveform != "sine") {
        throw usage_error("--waveform must be sine or square, got \"" + a.waveform + "\"");
    }
    capture_meta meta;
    try {
        meta = sim::make_meta(request);
    } catch (const domain_error& e) {
        throw usage_error(e.what());
    }
    const any_layout layout = layout_of(meta);

    sim::render_options options;
    options.supersampling = a.supersampling;
    options.noise = a.noise;
    options.intensity = a.intensity;

    // What the user programmed; the rig's hidden physics goes to the truth files.
    nlohmann::json extra;
    extra["simulation"] = {{"scene", a.scene},       {"preset", a.preset},
                           {"plan", a.plan},         {"noise", a.noise},
                           {"seed", a.seed},         {"supersampling", a.supersampling},
                           {"waveform", a.waveform}, {"simultaneous", a.simultaneous}};
    if (a.target.distance_m) extra["simulation"]["target_distance_m"] = *a.target.distance_m;
    if (a.target.speed_mps) extra["simulation"]["target_speed_mps"] = *a.target.speed_mps;
    if (a.no_falloff) extra["simulation"]["falloff"] = false;

    const auto render_step = [&](std::size_t i, const std::filesystem::path& dir, bool overwrite) {
        capture_meta step_meta;
        try {
            step_meta = apply_sweep_step(meta, steps[i]);
        } catch (const domain_error& e) {
            throw usage_error(std::string("--sweep: ") + e.what());
        }
        options.seed = a.seed + i; // independent noise per step, the same rig
        const std::string what = a.sweep.empty()
                                     ? std::string("simulate: rendering")
                                     : "simulate: rendering step " + std::to_string(i + 1) +
                                           " of " + std::to_string(steps.size());
        progress_meter meter(err, what);
        options.progress = [&](double f) { meter(f); };
        const sim::simulation result = sim::render(scene, dev, step_meta, layout, options);
        meter.finish();
        nlohmann::json keys = extra;
        keys["simulation"]["seed"] = options.seed;
        if (!a.sweep.empty()) keys["sweep_step"] = sweep_step_json(i, steps[i]);
        sim::write_simulation(dir, result, dev, overwrite, keys);
    };
    const sim::sequence_request sequence{a.frames, a.frames_per_second};
    if (a.frames > 0) {
        std::size_t frame = 0;
        progress_meter meter(err, "simulate: rendering " + std::to_string(a.frames) + " frames");
        options.seed = a.seed;
        options.progress = [&](double f) {
            meter((static_cast<double>(frame) + f) / static_cast<double>(a.frames));
        };
        sim::write_simulated_sequence(
            a.out, scene, dev, meta, layout, options, sequence, a.overwrite,
            [&](std::size_t n) {
                nlohmann::json keys = extra;
                keys["simulation"]["seed"] = sim::frame_seed(a.seed, n);
                keys["sequence_frame"] = {
                    {"index", n}, {"start_s", static_cast<double>(n) / a.frames_per_second}};
                return keys;
            },
            [&](std::size_t n) { frame = n; });
        meter.finish();
    } else if (a.sweep.empty())
        render_step(0, a.out, a.overwrite);
    else
        write_sweep_folder(
            a.out, a.overwrite, a.sweep, steps,
            [&](std::size_t i, const std::filesystem::path& dir) { render_step(i, dir, false); });

    out << "wrote " << a.out << ": scene " << a.scene << ", " << a.preset << " " << meta.width
        << " x " << meta.height << ", plan " << a.plan << " (" << meta.subframes.size()
        << " subframes, f_g = " << plan.illumination_hz() / 1e6
        << " MHz, T = " << plan.exposure_s() * 1e3 << " ms), layout " << a.layout
        << (a.simultaneous ? " (simultaneous)" : "") << ", noise " << (a.noise ? "on" : "off")
        << " (seed " << a.seed << ")";
    if (!a.sweep.empty())
        out << "; sweep of " << steps.size() << " steps in step_"
            << std::string(step_folder_name(0, steps.size()).size() - 5, 'N') << " (seeds "
            << a.seed << " to " << a.seed + steps.size() - 1 << ")";
    if (a.frames > 0)
        out << "; sequence of " << a.frames << " frames at " << a.frames_per_second << " fps ("
            << io::frame_folder_name(0, a.frames) << " to "
            << io::frame_folder_name(a.frames - 1, a.frames) << ", frame n rendered n / "
            << a.frames_per_second << " s later)";
    if (a.rig.rig != "ideal") out << ", rig " << a.rig.rig;
    out << "\n";
    return 0;
}

} // namespace dtof::tool
