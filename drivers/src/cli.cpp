#include "dtof/drivers/cli.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <ostream>

#include <dtof/core/error.hpp>

#include "dtof/drivers/errors.hpp"
#include "dtof/drivers/replay_camera.hpp"
#include "dtof/drivers/signal_generator.hpp"
#include "dtof/drivers/usb_camera.hpp"
#include "dtof/drivers/usb_context.hpp"
#include "dtof/drivers/usb_transport.hpp"
#include "dtof/drivers/usbtmc_device.hpp"

#if __has_include(<dtof/sim/render.hpp>) && __has_include(<dtof/sim/presets.hpp>) && \
    __has_include(<dtof/sim/scenes.hpp>)
#include <dtof/sim/presets.hpp>
#include <dtof/sim/scenes.hpp>

#include "dtof/drivers/sim_renderer.hpp"
#define DTOF_DRIVERS_HAVE_SIM 1
#else
#define DTOF_DRIVERS_HAVE_SIM 0
#endif

namespace dtof::drivers {

namespace {

/// Bad command-line usage (exit status 2).
struct usage_error : driver_error {
    using driver_error::driver_error;
};

constexpr std::uint16_t vid_keysight = 0x0957, vid_rigol = 0x1AB1, vid_siglent = 0xF4EC,
                        vid_siglent2 = 0xF4ED, vid_pmd = 0x1C28;

bool generator_vendor(std::uint16_t v) {
    return v == vid_keysight || v == vid_rigol || v == vid_siglent || v == vid_siglent2;
}

std::string lower(std::string s) {
    for (auto& c : s)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string trim(const std::string& s) {
    std::size_t a = 0, b = s.size();
    while (a < b && std::isspace(static_cast<unsigned char>(s[a])))
        ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1])))
        --b;
    return s.substr(a, b - a);
}

/// "30MHz" -> 3e7 with the scale of the unit; `units` maps lower-case suffixes.
double quantity(const std::string& text, const std::vector<std::pair<std::string, double>>& units,
                const char* what) {
    const std::string t = trim(text);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || !std::isfinite(v))
        throw dtof::domain_error(std::string("plan: the ") + what + " \"" + t +
                                 "\" is not a number");
    const std::string unit = lower(trim(std::string(end)));
    if (unit.empty()) return v;
    for (const auto& [u, scale] : units)
        if (u == unit) return v * scale;
    std::string known;
    for (const auto& [u, scale] : units)
        known += (known.empty() ? "" : ", ") + u;
    throw dtof::domain_error(std::string("plan: unknown unit \"") + unit + "\" for the " + what +
                             "; use " + known);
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
    if (name.empty() || name == "keysight") return generator_family::keysight_trueform;
    if (name == "rigol") return generator_family::rigol_dg1000z;
    if (name == "siglent") return generator_family::siglent_sdg;
    throw usage_error("--generator emulated:" + name + ": expected keysight, rigol or siglent");
}

bool generator_model(std::string s) {
    s = lower(s);
    // Keysight/Agilent Trueform 335xxB / 336xxA, Rigol DG1000Z, Siglent SDG.
    for (std::size_t i = 0; i + 5 <= s.size(); ++i) {
        const auto digits = [&](std::size_t at, std::size_t n) {
            for (std::size_t k = 0; k < n; ++k)
                if (at + k >= s.size() || !std::isdigit(static_cast<unsigned char>(s[at + k])))
                    return false;
            return true;
        };
        const bool word_start = i == 0 || !std::isalnum(static_cast<unsigned char>(s[i - 1]));
        if (!word_start) continue;
        if ((s.compare(i, 3, "335") == 0 || s.compare(i, 3, "336") == 0) && digits(i, 5))
            return true;
        if (s.compare(i, 3, "dg1") == 0 && digits(i + 2, 4) && i + 6 < s.size() && s[i + 6] == 'z')
            return true;
        if (s.compare(i, 3, "sdg") == 0) return true;
    }
    return false;
}

} // namespace

device_role classify_device(const usb_device_info& d) {
    if (d.vendor_id == vid_pmd) return device_role::camera;
    const bool usbtmc = d.find_interface(usbtmc_interface_class, usbtmc_interface_subclass);
    if (!usbtmc && !generator_vendor(d.vendor_id)) return device_role::other;
    if (d.vendor_id == vid_rigol && d.product_id == 0x0642)
        return device_role::generator; // DG1000Z
    if (generator_model(d.product) || generator_model(d.serial_number))
        return device_role::generator;
    return device_role::instrument;
}

bool device_selected(const usb_device_info& d, const std::string& selector) {
    if (selector.empty()) return false;
    if (!d.serial_number.empty() && d.serial_number == selector) return true;
    if (!d.port_path.empty() && d.port_path == selector) return true;
    return selector == std::to_string(d.bus) + "." + std::to_string(d.address);
}

int run_devices(std::ostream& out, std::ostream& err) {
    (void)err;
    std::vector<usb_device_info> all;
    try {
        usb_context ctx;
        all = ctx.enumerate({}, true);
    } catch (const driver_error& e) {
        out << "No USB devices can be listed: " << e.what() << "\n";
        return 0;
    }
    int shown = 0;
    bool permission = false;
    for (const auto& d : all) {
        std::string kind;
        const auto role = classify_device(d);
        if (role == device_role::generator)
            kind = "generator ";
        else if (role == device_role::instrument)
            kind = "instrument";
        else if (role == device_role::camera)
            kind = "camera    ";
        else
            continue;
        ++shown;
        out << kind << "  " << d.id();
        if (!d.manufacturer.empty() || !d.product.empty())
            out << "  " << d.manufacturer << (d.manufacturer.empty() ? "" : " ") << d.product;
        if (!d.serial_number.empty()) out << "  serial " << d.serial_number;
        if (!d.port_path.empty()) out << "  path " << d.port_path;
        if (const auto* i = d.find_interface(usbtmc_interface_class, usbtmc_interface_subclass))
            out << "  [USBTMC interface " << int(i->number)
                << (i->interface_protocol == 1 ? ", USB488" : "") << "]";
        if (role == device_role::instrument) out << "  [not a supported signal generator]";
        if (role == device_role::camera)
            out << "  [PMD; its protocol is not public: use --camera usb:DESCRIPTOR with a known "
                   "stream "
                   "format]";
        out << "\n";
        if (!d.strings_note.empty()) {
            out << "    " << d.strings_note << "\n";
            permission = permission || d.strings_note.find("permission") != std::string::npos;
        }
    }
    if (shown == 0) {
        out << "No supported signal generator or camera found: ";
        if (all.empty()) {
            std::error_code ec;
            if (!std::filesystem::exists("/dev/bus/usb", ec))
                out << "no USB bus is visible (/dev/bus/usb is missing; inside a container, pass "
                       "the "
                       "bus through, e.g. --device /dev/bus/usb).\n";
            else
                out << "no USB devices are connected, or none can be seen (check the cable and "
                       "the permissions on /dev/bus/usb).\n";
        } else {
            out << all.size() << " USB device(s) present, none with a USBTMC interface or a known "
                << "vendor id (Keysight 0957, Rigol 1ab1, Siglent f4ec/f4ed, PMD 1c28).\n";
        }
    } else if (permission) {
        out << "Some devices could not be opened: add the udev rule shown above and replug them.\n";
    }
    return 0;
}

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
    const double f = quantity(parts[0], {{"hz", 1.0}, {"khz", 1e3}, {"mhz", 1e6}, {"ghz", 1e9}},
                              "illumination frequency");
    const double t = quantity(parts[1], {{"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}}, "exposure");
    long long offset = 1;
    if (parts.size() == 3) {
        char* end = nullptr;
        offset = std::strtoll(parts[2].c_str(), &end, 10);
        if (parts[2].empty() || *end)
            throw dtof::domain_error("plan: the offset \"" + parts[2] + "\" is not an integer");
    }
    return make_plan(f, t, offset);
}

int run_capture(const capture_options& opt, std::ostream& out, std::ostream& err) {
    try {
        frequency_plan plan;
        try {
            plan = parse_plan_text(opt.plan);
        } catch (const dtof::error& e) {
            throw usage_error(std::string("--plan: ") + e.what());
        }
        if (opt.out.empty()) throw usage_error("--out: give the capture folder to write");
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
        for (const auto& g : exposure_groups(subframes, layout))
            for (int j : g) {
                const auto& s = subframes[static_cast<std::size_t>(j)];
                const std::size_t in = layout == "dual_sensor"
                                           ? static_cast<std::size_t>(s.sensor)
                                           : (s.pixels == pixel_set::odd ? 1u : 0u);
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
                                  ": expected emulated[:keysight|rigol|siglent], usb, usb:VID:PID, "
                                  "or serial numbers / bus paths; " +
                                  e.what());
            }
            if (found.size() < generators_needed)
                throw usage_error(
                    "--generator " + opt.generator + ": names " + std::to_string(found.size()) +
                    " generator(s), the capture needs " + std::to_string(generators_needed) +
                    " (expected emulated[:keysight|rigol|siglent], usb, usb:VID:PID, "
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
            int width = 0, height = 0;
#if DTOF_DRIVERS_HAVE_SIM
            const auto preset = sim::preset(opt.preset);
            width = preset.camera.width;
            height = preset.camera.height;
            if (!render) {
                simulator_setup s;
                s.scene = sim::make_scene(opt.scene);
                s.device = sim::device{preset.camera, preset.sensor, preset.light};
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
#else
            width = 160;
            height = 120;
            if (!render)
                throw usage_error("--camera sim: this build has no simulator; pass a renderer");
#endif
            sensor_noise noise;
#if DTOF_DRIVERS_HAVE_SIM
            if (!opt.renderer) {
                const auto& sensor = preset.sensor;
                noise = {sensor.read_noise_e, sensor.gain_e_per_dn, sensor.dark_current_e_per_s,
                         sensor.capacity_e(), !opt.noise};
            }
#endif
            for (int s = 0; s < sensors; ++s) {
                auto cam = std::make_unique<simulated_camera>(render, width, height, s);
                cam->set_noise(noise);
                cameras.push_back(std::move(cam));
            }
        } else if (replay_camera_spec) {
            const std::filesystem::path dir = opt.camera.substr(7);
            for (int s = 0; s < sensors; ++s)
                cameras.push_back(
                    std::make_unique<replay_camera>(replay_camera::from_folder(dir, s)));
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
        const auto acquired = acquire(plan, subframes, layout, cfg, rig);
        write_acquired(opt.out, acquired, opt.overwrite);
        out << "wrote " << opt.out.string() << ": " << acquired.cap.meta.subframes.size()
            << " subframes, " << acquired.cap.raw.planes << " planes of " << acquired.cap.meta.width
            << " x " << acquired.cap.meta.height
            << ", f_g = " << format_scpi_number(plan.illumination_hz())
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

} // namespace dtof::drivers
