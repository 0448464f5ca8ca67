// dtof capture: a generator and a camera (emulated, simulated, replayed or on
// USB) driven by the capture sequencer (dtof::drivers), its capture written
// as a capture folder (dtof::io).
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <dtof/core/error.hpp>
#include <dtof/core/quantity.hpp>
#include <dtof/drivers/capture_folder.hpp>
#include <dtof/drivers/device_role.hpp>
#include <dtof/drivers/dialect_registry.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/replay_camera.hpp>
#include <dtof/drivers/signal_generator.hpp>
#include <dtof/drivers/sim_renderer.hpp>
#include <dtof/drivers/usb_camera.hpp>
#include <dtof/drivers/usb_context.hpp>
#include <dtof/drivers/usb_transport.hpp>
#include <dtof/drivers/usbtmc_device.hpp>
#include <dtof/io/capture.hpp>
#include <dtof/io/sequence.hpp>
#include <dtof/sim/presets.hpp>
#include <dtof/sim/scenes.hpp>
#include <dtof/sim/write.hpp>

#include "commands.hpp"
#include "hardware.hpp"
#include "rig_options.hpp"

namespace dtof::tool {

using namespace dtof::drivers;

namespace {

std::string trim(const std::string& s) {
    std::size_t a = 0, b = s.size();
    while (a < b && std::isspace(static_cast<unsigned char>(s[a])))
        ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1])))
        --b;
    return s.substr(a, b - a);
}

bool is_generator(const usb_device_info& d) {
    return classify_device(d) == device_role::generator;
}

std::vector<usb_device_info> find_generators(const usb_context& ctx, const std::string& spec) {
    std::vector<usb_device_info> all = ctx.enumerate({}, true), out;
    if (spec == "usb") {
        for (auto& d : all)
            if (is_generator(d)) out.push_back(d);
        return out;
    }
    const std::string ids = spec.rfind("usb:", 0) == 0 ? spec.substr(4) : spec;
    const auto colon = ids.find(':');
    if (colon == std::string::npos) {
        // Serial numbers or bus paths, in the order given.
        std::size_t start = 0;
        for (std::size_t i = 0; i <= ids.size(); ++i)
            if (i == ids.size() || ids[i] == ',') {
                const std::string sel = trim(ids.substr(start, i - start));
                start = i + 1;
                if (sel.empty()) continue;
                std::vector<usb_device_info> hit;
                for (auto& d : all)
                    if (device_selected(d, sel)) hit.push_back(d);
                if (hit.empty())
                    throw driver_error(
                        "--generator: no USB device has serial number or bus path '" + sel +
                        "' ('dtof devices' lists them)");
                if (hit.size() > 1)
                    throw driver_error("--generator: '" + sel + "' names " +
                                       std::to_string(hit.size()) +
                                       " devices; give the bus path instead");
                if (!is_generator(hit.front()))
                    throw driver_error("--generator: " + hit.front().id() + " (" +
                                       hit.front().product +
                                       ") is not a supported signal generator");
                out.push_back(hit.front());
            }
        return out;
    }
    // usb:VID:PID
    char* e1 = nullptr;
    char* e2 = nullptr;
    const std::string vs = ids.substr(0, colon), ps = ids.substr(colon + 1);
    const long vid = std::strtol(vs.c_str(), &e1, 16), pid = std::strtol(ps.c_str(), &e2, 16);
    if (vs.empty() || ps.empty() || *e1 || *e2 || vid < 0 || vid > 0xFFFF || pid < 0 ||
        pid > 0xFFFF)
        throw usage_error("--generator " + spec + ": VID and PID are 4-digit hexadecimal numbers");
    for (auto& d : all)
        if (d.vendor_id == vid && d.product_id == pid) out.push_back(d);
    return out;
}

generator_family family_of(const std::string& name) {
    if (name.empty()) return generator_family::keysight_trueform;
    if (const auto* e = find_dialect(name)) return e->family;
    throw usage_error("--generator emulated:" + name + ": expected " + dialect_names());
}

} // namespace

frequency_plan parse_plan_text(const std::string& text) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= text.size(); ++i)
        if (i == text.size() || text[i] == ',') {
            parts.push_back(trim(text.substr(start, i - start)));
            start = i + 1;
        }
    if (parts.size() < 2 || parts.size() > 3)
        throw dtof::domain_error("plan \"" + text +
                                 "\": expected F,T[,offset], e.g. 30MHz,1.5ms or 30e6,1.5e-3,1");
    const double f = parse_quantity(parts[0], frequency_unit, "plan: the illumination frequency");
    const double t = parse_quantity(parts[1], time_unit, "plan: the exposure");
    long long offset = 1;
    if (parts.size() == 3) {
        char* end = nullptr;
        offset = std::strtoll(parts[2].c_str(), &end, 10);
        if (parts[2].empty() || *end)
            throw dtof::domain_error("plan: the offset \"" + parts[2] + "\" is not an integer");
    }
    return make_plan(f, t, offset);
}

int run_capture(const capture_args& opt, std::ostream& out, std::ostream& err) {
    try {
        frequency_plan plan;
        try {
            plan = parse_plan_text(opt.plan);
        } catch (const dtof::error& e) {
            throw usage_error(std::string("--plan: ") + e.what());
        }
        if (opt.out.empty()) throw usage_error("--out: give the capture folder to write");
        if (opt.frames > 0 && !opt.sweep.empty())
            throw usage_error("--frames and --sweep: give one of them (a sequence or a sweep)");
        const std::string layout = opt.layout;
        std::vector<subframe> subframes;
        if (opt.subframes) {
            subframes = *opt.subframes;
        } else {
            try {
                subframes = default_subframes(plan, layout);
            } catch (const sequence_error& e) {
                throw usage_error(std::string("--layout: ") + e.what());
            }
        }
        const bool sim_camera = opt.camera == "sim";
        const bool replay_camera_spec = opt.camera.rfind("replay:", 0) == 0;
        const bool usb_camera_spec = opt.camera.rfind("usb:", 0) == 0;
        if (!sim_camera && !replay_camera_spec && !usb_camera_spec)
            throw usage_error("--camera " + opt.camera +
                              ": expected sim, replay:DIR or usb:DESCRIPTOR");
        const bool rig_chosen = opt.rig.rig != "ideal" || opt.rig.fixed_pattern_rad ||
                                opt.rig.gain_spread || opt.rig.exposure_error != 0.0 ||
                                opt.rig.rig_seed || opt.target.distance_m || opt.target.speed_mps;
        if (rig_chosen && !sim_camera)
            throw usage_error("--rig, --fixed-pattern, --gain-spread, --exposure-error, "
                              "--rig-seed, --target-distance and --target-speed describe the "
                              "simulated camera; they need --camera sim");
        std::vector<sweep_step> steps{sweep_step{}};
        if (!opt.sweep.empty()) steps = sweep_steps(opt.sweep);
        sim::rig hidden;
        sim::scene scene;
        if (sim_camera && !opt.renderer) {
            hidden = make_rig(opt.rig);
            scene = make_target_scene(opt.scene, opt.target);
        }

        sequencer_config cfg = opt.sequencer.value_or(sequencer_config{});
        if (!opt.sequencer && (sim_camera || replay_camera_spec)) {
            cfg.simulated_spacing_s = 2.0 * plan.exposure_s();
            cfg.settle = std::chrono::microseconds(0);
        }
        int sensors = 0;
        for (const auto& s : subframes)
            sensors = std::max(sensors, s.sensor + 1);
        // Generators the routes of this capture need.
        std::size_t generators_needed = cfg.illumination.generator + 1;
        for (const auto& p : subframe_placements(subframes, layout)) {
            const auto in = static_cast<std::size_t>(p.input);
            if (in < cfg.sensor_inputs.size())
                generators_needed =
                    std::max(generators_needed, cfg.sensor_inputs[in].generator + 1);
        }

        // --- generators ---
        std::unique_ptr<usb_context> ctx;
        const auto context = [&]() -> usb_context& {
            if (!ctx) ctx = std::make_unique<usb_context>();
            return *ctx;
        };
        std::vector<std::unique_ptr<transport>> transports;
        std::vector<std::unique_ptr<usbtmc_device>> sessions;
        std::vector<std::unique_ptr<signal_generator>> generators;
        if (opt.generator == "emulated" || opt.generator.rfind("emulated:", 0) == 0) {
            const auto family = family_of(opt.generator.size() > 9 ? opt.generator.substr(9) : "");
            for (std::size_t i = 0; i < generators_needed; ++i)
                transports.push_back(std::make_unique<emulated_generator>(
                    family, 2, i == 0 ? opt.faults : emulator_faults{}));
        } else if (opt.generator == "usb" || opt.generator.rfind("usb:", 0) == 0) {
            const auto found = find_generators(context(), opt.generator);
            if (found.size() < generators_needed)
                throw driver_error(
                    "--generator " + opt.generator + ": " + std::to_string(found.size()) +
                    " generator(s) found, the capture needs " + std::to_string(generators_needed) +
                    " ('dtof devices' lists them)");
            for (std::size_t i = 0; i < generators_needed; ++i)
                transports.push_back(usb_transport::open_usbtmc(context(), found[i]));
        } else {
            // Serial numbers or bus paths.
            std::vector<usb_device_info> found;
            try {
                found = find_generators(context(), opt.generator);
            } catch (const driver_error& e) {
                throw usage_error("--generator " + opt.generator +
                                  ": expected emulated[:" + dialect_names("|", "|") +
                                  "], usb, usb:VID:PID, "
                                  "or serial numbers / bus paths; " +
                                  e.what());
            }
            if (found.size() < generators_needed)
                throw usage_error(
                    "--generator " + opt.generator + ": names " + std::to_string(found.size()) +
                    " generator(s), the capture needs " + std::to_string(generators_needed) +
                    " (expected emulated[:" + dialect_names("|", "|") +
                    "], usb, usb:VID:PID, "
                    "or serial numbers / bus paths separated by ',')");
            for (std::size_t i = 0; i < generators_needed; ++i)
                transports.push_back(usb_transport::open_usbtmc(context(), found[i]));
        }
        for (auto& t : transports) {
            usbtmc_quirks q;
            if (auto* u = dynamic_cast<usb_transport*>(t.get()))
                q = find_usbtmc_quirks(u->device().info().vendor_id, u->device().info().product_id);
            sessions.push_back(std::make_unique<usbtmc_device>(*t, q));
            sessions.back()->clear();
            generators.push_back(std::make_unique<signal_generator>(*sessions.back()));
            out << "generator " << generators.size() - 1 << ": " << generators.back()->describe()
                << "\n";
        }

        // --- cameras ---
        std::vector<std::unique_ptr<camera>> cameras;
        if (sim_camera) {
            exposure_renderer render = opt.renderer;
            const auto preset = sim::preset(opt.preset);
            const int width = preset.camera.width, height = preset.camera.height;
            if (!render) {
                simulator_setup s;
                s.scene = scene;
                s.device = sim::device{preset.camera, preset.sensor, preset.light, hidden};
                s.illumination_hz = plan.illumination_hz();
                s.layout = layout;
                s.options.noise = opt.noise;
                s.options.seed = opt.seed;
                s.illumination_harmonics = cfg.illumination_harmonics;
                s.sensor_harmonics = cfg.sensor_harmonics;
                s.registration = cfg.registration;
                render = simulator_renderer(std::move(s));
            }
            if (!cfg.camera_intrinsics) cfg.camera_intrinsics = preset.camera.intrinsics;
            sensor_noise noise;
            if (!opt.renderer) {
                const auto& sensor = preset.sensor;
                noise = {sensor.read_noise_e, sensor.gain_e_per_dn, sensor.dark_current_e_per_s,
                         sensor.capacity_e(), !opt.noise};
            }
            for (int s = 0; s < sensors; ++s) {
                auto cam = std::make_unique<simulated_camera>(render, width, height, s);
                cam->set_noise(noise);
                cameras.push_back(std::move(cam));
            }
        } else if (replay_camera_spec) {
            const std::filesystem::path dir = opt.camera.substr(7);
            const capture recorded = dtof::io::read_capture(dir);
            for (int s = 0; s < sensors; ++s)
                cameras.push_back(std::make_unique<replay_camera>(recorded, s, dir));
        } else {
            const std::string specs = opt.camera.substr(4);
            std::vector<usb_camera_descriptor> ds;
            std::size_t start = 0;
            for (std::size_t i = 0; i <= specs.size(); ++i)
                if (i == specs.size() || specs[i] == ';') {
                    try {
                        ds.push_back(parse_camera_descriptor(specs.substr(start, i - start)));
                    } catch (const camera_error& e) {
                        throw usage_error(std::string("--camera: ") + e.what());
                    }
                    start = i + 1;
                }
            std::vector<usb_camera_descriptor> by_sensor(static_cast<std::size_t>(sensors));
            for (std::size_t i = 0; i < ds.size(); ++i) {
                if (ds.size() > 1 && ds[i].sensor == 0) ds[i].sensor = static_cast<int>(i);
                if (ds[i].sensor < sensors)
                    by_sensor[static_cast<std::size_t>(ds[i].sensor)] = ds[i];
            }
            if (static_cast<int>(ds.size()) < sensors)
                throw usage_error("--camera: the capture uses " + std::to_string(sensors) +
                                  " sensors; give one descriptor per sensor, separated by ';'");
            for (const auto& d : by_sensor)
                cameras.push_back(std::make_unique<usb_camera>(context(), d));
        }

        capture_rig rig;
        for (auto& g : generators)
            rig.generators.push_back(g.get());
        for (auto& c : cameras)
            rig.cameras.push_back(c.get());
        // The simulated camera's rig, written beside its captures as the
        // simulator does (capture-format.md, "Ground truth"); none for others.
        std::optional<sim::device> simulated;
        if (sim_camera && !opt.renderer) {
            const auto preset = sim::preset(opt.preset);
            simulated = sim::device{preset.camera, preset.sensor, preset.light, hidden};
        }
        const auto write_one = [&](const std::filesystem::path& dir, const acquired_capture& a,
                                   bool overwrite, nlohmann::json extra) {
            extra["acquisition"] = acquisition_json(a.log);
            std::function<void(const std::filesystem::path&)> truth;
            if (simulated)
                truth = [&](const std::filesystem::path& staging) {
                    sim::write_rig_truth(staging, *simulated, a.cap.meta);
                };
            dtof::io::write_capture(dir, a.cap, nullptr, overwrite, extra, truth);
        };
        if (opt.frames > 0) {
            // Every frame is acquired before any is written, so that writing
            // does not delay the next frame; each frame's start is the host
            // clock when its capture began.
            std::vector<acquired_capture> frames;
            io::sequence_info seq;
            seq.clock = "host clock: each frame starts when the host began its capture, from the "
                        "first frame's start; each frame's meta.json times are its own";
            std::chrono::steady_clock::time_point origin{};
            for (std::size_t n = 0; n < opt.frames; ++n) {
                const auto began = std::chrono::steady_clock::now();
                if (n == 0) origin = began;
                frames.push_back(acquire(plan, subframes, layout, cfg, rig));
                seq.frames.push_back({io::frame_folder_name(n, opt.frames),
                                      std::chrono::duration<double>(began - origin).count()});
            }
            const double span =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - origin).count();
            // The mean rate over the frames; one frame: the rate its capture allows.
            seq.frames_per_second =
                opt.frames > 1 ? static_cast<double>(opt.frames - 1) / seq.frames.back().start_s
                               : 1.0 / span;
            io::write_sequence(
                opt.out, seq,
                [&](std::size_t n, const std::filesystem::path& dir) {
                    nlohmann::json extra = nlohmann::json::object();
                    extra["sequence_frame"] = {{"index", n}, {"start_s", seq.frames[n].start_s}};
                    write_one(dir, frames[n], false, extra);
                },
                opt.overwrite);
            out << "wrote " << opt.out.string() << ": sequence of " << opt.frames << " frames ("
                << seq.frames.front().folder << " to " << seq.frames.back().folder << ") at "
                << format_scpi_number(seq.frames_per_second, 6) << " fps (host clock), "
                << subframes.size()
                << " subframes each, f_g = " << format_scpi_number(plan.illumination_hz())
                << " Hz, T = " << format_scpi_number(plan.exposure_s(), 9) << " s, layout "
                << layout << "\n";
            return 0;
        }
        if (opt.sweep.empty()) {
            const auto acquired = acquire(plan, subframes, layout, cfg, rig);
            write_one(opt.out, acquired, opt.overwrite, nlohmann::json::object());
            out << "wrote " << opt.out.string() << ": " << acquired.cap.meta.subframes.size()
                << " subframes, " << acquired.cap.raw.planes << " planes of "
                << acquired.cap.meta.width << " x " << acquired.cap.meta.height
                << ", f_g = " << format_scpi_number(plan.illumination_hz())
                << " Hz, T = " << format_scpi_number(plan.exposure_s(), 9) << " s, layout "
                << layout << "\n";
            return 0;
        }
        // A sweep: the same subframes, offset per step, on the same rig.
        capture_meta nominal;
        nominal.subframes = subframes;
        write_sweep_folder(opt.out, opt.overwrite, opt.sweep, steps,
                           [&](std::size_t i, const std::filesystem::path& dir) {
                               capture_meta stepped;
                               try {
                                   stepped = apply_sweep_step(nominal, steps[i]);
                               } catch (const dtof::domain_error& e) {
                                   throw usage_error(std::string("--sweep: ") + e.what());
                               }
                               sequencer_config c = cfg;
                               c.off_plan_sensor_frequencies = steps[i].frequency_offset_hz != 0.0;
                               const auto acquired =
                                   acquire(plan, stepped.subframes, layout, c, rig);
                               nlohmann::json extra = nlohmann::json::object();
                               extra["sweep_step"] = sweep_step_json(i, steps[i]);
                               write_one(dir, acquired, false, extra);
                           });
        out << "wrote " << opt.out.string() << ": sweep of " << steps.size() << " steps ("
            << step_folder_name(0, steps.size()) << " to "
            << step_folder_name(steps.size() - 1, steps.size()) << "), " << subframes.size()
            << " subframes each, f_g = " << format_scpi_number(plan.illumination_hz())
            << " Hz, T = " << format_scpi_number(plan.exposure_s(), 9) << " s, layout " << layout
            << "\n";
        return 0;
    } catch (const usage_error& e) {
        err << "dtof capture: " << e.what() << "\n";
        return 2;
    } catch (const dtof::error& e) {
        err << "dtof capture: " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        err << "dtof capture: " << e.what() << "\n";
        return 1;
    }
}

} // namespace dtof::tool
