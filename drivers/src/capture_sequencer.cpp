#include "dtof/drivers/capture_sequencer.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <variant>

#include <dtof/core/constants.hpp>
#include <dtof/layout/checks.hpp>
#include <dtof/layout/registry.hpp>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

namespace {

using host_clock = std::chrono::steady_clock;

double seconds_between(host_clock::time_point a, host_clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

/// Stops started cameras however the sequence ends.
struct camera_guard {
    std::vector<camera*> started;
    ~camera_guard() {
        for (auto* c : started) {
            try {
                c->stop();
            } catch (...) {
                // The sequence already failed or finished; a stop error adds nothing.
            }
        }
    }
};

/// The phase [rad, in (-pi, pi]] that a channel at `frequency_hz`, restarted
/// by a phase sync, lags a free-running one started at the first sync by,
/// `whole_exposures` exposures of `exposure_s` later: 2 pi f n T modulo 2 pi.
/// 0 when f T is a whole number of periods (to the generator's 1e-9), the
/// case of every orthogonal plan. Computed from the fractional periods per
/// exposure so that long captures lose no precision.
double restart_lag_rad(double frequency_hz, double exposure_s, long long whole_exposures) {
    const double hi = frequency_hz * exposure_s;
    const double lo = std::fma(frequency_hz, exposure_s, -hi);
    const double whole = std::round(hi);
    const double frac = (hi - whole) + lo; // f T minus the nearest integer
    if (std::fabs(frac) <= 1e-9 * std::max(1.0, whole) || whole_exposures == 0) return 0.0;
    const double cycles = static_cast<double>(whole_exposures) * frac;
    return two_pi * (cycles - std::round(cycles));
}

/// x wrapped into [0, 2 pi).
double wrap_turn(double x) {
    double r = x - two_pi * std::floor(x / two_pi);
    return (r >= two_pi || r < 0.0) ? 0.0 : r;
}

/// The layout registered as `name`; sequence_error naming the known ones.
any_layout registered_layout(const std::string& name, const std::string& context) {
    try {
        return layout_registry::global().make(name);
    } catch (const layout_error& e) {
        throw sequence_error(context + e.what() +
                             " (a layout of the program's own is registered with "
                             "dtof::layout_registry::global().add<L>())");
    }
}

/// The layout's arrangement of `n` subframes; sequence_error if it has none.
arrangement arrangement_of(const any_layout& layout, int n, const std::string& context) {
    if (!layout.arranges())
        throw sequence_error(context + "layout \"" + std::string(layout.name()) +
                             "\" has no arrange(int) member, so it does not say which subframes "
                             "expose together nor which sensor input drives each; give it one "
                             "(include/dtof/layout/arrangement.hpp) to capture with it");
    try {
        return layout.arrange(n);
    } catch (const layout_error& e) {
        throw sequence_error(context + e.what());
    }
}

/// "plane 0, pixels "all", sensor 0, layout parameters {"cell": 2}"
std::string where(const subframe& s) {
    std::ostringstream o;
    o << "plane " << s.plane << ", pixels \"" << layout_checks::pixels_name(s.pixels)
      << "\", sensor " << s.sensor;
    if (!s.layout_params.empty()) {
        o << ", layout parameters {";
        const char* sep = "";
        for (const auto& [key, value] : s.layout_params.items()) {
            o << sep << '"' << key << "\": ";
            if (const auto* t = std::get_if<std::string>(&value))
                o << '"' << *t << '"';
            else
                o << std::get<double>(value);
            sep = ", ";
        }
        o << '}';
    }
    return o.str();
}

std::string where(const placement& p) {
    subframe s;
    s.plane = p.plane;
    s.pixels = p.pixels;
    s.sensor = p.sensor;
    s.layout_params = p.layout_params;
    return where(s);
}

/// subframe_placements for a layout already looked up.
std::vector<placement> placements_in(const std::vector<subframe>& subframes,
                                     const any_layout& layout, const arrangement& a) {
    const std::string name(layout.name());
    std::vector<placement> out;
    std::vector<int> taken(a.subframes.size(), -1);
    for (std::size_t j = 0; j < subframes.size(); ++j) {
        const auto& s = subframes[j];
        std::size_t k = 0;
        while (k < a.subframes.size() && !placed_at(s, a.subframes[k]))
            ++k;
        if (k == a.subframes.size())
            throw sequence_error(
                "capture: subframe " + std::to_string(j) + " (" + where(s) +
                ") is not where layout \"" + name + "\" arranges any of " +
                std::to_string(subframes.size()) + " subframes; it places subframe " +
                std::to_string(j) + " on " + where(a.subframes[j]) +
                "; put each subframe where the layout places one (default_subframes(plan, \"" +
                name + "\") does)");
        if (taken[k] >= 0)
            throw sequence_error("capture: subframes " + std::to_string(taken[k]) + " and " +
                                 std::to_string(j) + " are both on " + where(s) + " in layout \"" +
                                 name + "\"; each subframe needs samples of its own");
        taken[k] = static_cast<int>(j);
        out.push_back(a.subframes[k]);
    }
    return out;
}

} // namespace

std::vector<placement> subframe_placements(const std::vector<subframe>& subframes,
                                           const std::string& layout) {
    if (subframes.empty()) return {};
    const any_layout l = registered_layout(layout, "capture: ");
    return placements_in(subframes, l,
                         arrangement_of(l, static_cast<int>(subframes.size()), "capture: "));
}

namespace {

std::vector<std::vector<int>> groups_of(const std::vector<placement>& placed) {
    std::map<int, std::vector<int>> by_slot;
    for (std::size_t j = 0; j < placed.size(); ++j)
        by_slot[placed[j].slot].push_back(static_cast<int>(j));
    std::vector<std::vector<int>> groups;
    for (auto& [slot, g] : by_slot)
        groups.push_back(std::move(g));
    return groups;
}

} // namespace

std::vector<std::vector<int>> exposure_groups(const std::vector<subframe>& subframes,
                                              const std::string& layout) {
    return groups_of(subframe_placements(subframes, layout));
}

std::vector<subframe> default_subframes(const frequency_plan& plan, const std::string& layout) {
    struct planned {
        bool heterodyne;
        double phase;
    };
    const planned three[] = {{true, 0.0}, {false, 0.0}, {false, pi / 2}};
    const std::string context = "no default subframes: ";
    const any_layout l = registered_layout(layout, context);
    const arrangement a = arrangement_of(l, 3, context);
    std::vector<subframe> out;
    for (int j = 0; j < 3; ++j) {
        subframe s;
        s.sensor_frequency_hz = three[j].heterodyne ? plan.heterodyne_hz() : plan.illumination_hz();
        s.phase_rad = three[j].phase;
        const auto& p = a.subframes[static_cast<std::size_t>(j)];
        s.plane = p.plane;
        s.pixels = p.pixels;
        s.sensor = p.sensor;
        s.layout_params = p.layout_params;
        out.push_back(s);
    }
    return out;
}

acquired_capture acquire(const frequency_plan& plan, const std::vector<subframe>& subframes,
                         const std::string& layout, const sequencer_config& cfg, capture_rig& rig) {
    // --- everything is checked before any instrument is touched ---------------
    const double T = plan.exposure_s();
    if (!(T > 0) || plan.k < 1 || plan.l < 1)
        throw sequence_error("capture: the frequency plan has no positive exposure and periods");
    if (subframes.empty()) throw sequence_error("capture: no subframes to measure");
    if (cfg.settle.count() < 0 || cfg.settle > cfg.max_settle)
        throw sequence_error("capture: settle time " + std::to_string(cfg.settle.count()) +
                             " us is outside 0.." + std::to_string(cfg.max_settle.count()) + " ms");
    int planes = 0;
    for (const auto& s : subframes) {
        if (s.plane < 0) throw sequence_error("capture: a subframe has a negative plane index");
        planes = std::max(planes, s.plane + 1);
    }
    {
        std::vector<bool> used(static_cast<std::size_t>(planes), false);
        for (const auto& s : subframes)
            used[static_cast<std::size_t>(s.plane)] = true;
        for (int p = 0; p < planes; ++p)
            if (!used[static_cast<std::size_t>(p)])
                throw sequence_error("capture: no subframe measures plane " + std::to_string(p) +
                                     "; number the planes 0.." + std::to_string(planes - 1));
    }
    const any_layout lay = registered_layout(layout, "capture: ");
    const arrangement arranged =
        arrangement_of(lay, static_cast<int>(subframes.size()), "capture: ");
    const std::vector<placement> placed = placements_in(subframes, lay, arranged);
    const auto groups = groups_of(placed);
    const auto input_of = [&](int j) { return placed[static_cast<std::size_t>(j)].input; };
    std::set<int> sensors;
    for (const auto& s : subframes)
        sensors.insert(s.sensor);
    const int sensors_needed = *sensors.rbegin() + 1;
    for (int s : sensors)
        if (static_cast<std::size_t>(s) >= rig.cameras.size() ||
            !rig.cameras[static_cast<std::size_t>(s)])
            throw sequence_error("capture: layout \"" + layout + "\" measures subframes on " +
                                 std::to_string(sensors_needed) + " sensor(s) but the rig has " +
                                 (s < static_cast<int>(rig.cameras.size())
                                      ? "no camera " + std::to_string(s)
                                      : std::to_string(rig.cameras.size()) + " camera(s)") +
                                 "; give it one camera per sensor, cameras[s] for sensor s");
    camera* first = rig.cameras[static_cast<std::size_t>(*sensors.begin())];
    const int width = first->width(), height = first->height();
    for (int s : sensors) {
        const camera* c = rig.cameras[static_cast<std::size_t>(s)];
        if (c->width() != width || c->height() != height)
            throw sequence_error("capture: camera " + std::to_string(s) + " is " +
                                 std::to_string(c->width()) + " x " + std::to_string(c->height()) +
                                 ", camera 0 " + std::to_string(width) + " x " +
                                 std::to_string(height));
    }
    const auto check_route = [&](const output_route& r, const std::string& what) {
        if (r.generator >= rig.generators.size() || !rig.generators[r.generator])
            throw sequence_error("capture: " + what + " is routed to generator " +
                                 std::to_string(r.generator) + ", but the rig has " +
                                 std::to_string(rig.generators.size()));
    };
    check_route(cfg.illumination, "the illumination");
    int inputs_needed = 0;
    for (const auto& p : placed)
        inputs_needed = std::max(inputs_needed, p.input + 1);
    for (const auto& g : groups) {
        std::map<int, int> plane_of_sensor;
        for (int j : g) {
            const auto& s = subframes[static_cast<std::size_t>(j)];
            const int in = input_of(j);
            if (static_cast<std::size_t>(in) >= cfg.sensor_inputs.size())
                throw sequence_error("capture: layout \"" + layout + "\" drives subframe " +
                                     std::to_string(j) + " from sensor input " +
                                     std::to_string(in) + " but only " +
                                     std::to_string(cfg.sensor_inputs.size()) +
                                     " inputs are routed; route " + std::to_string(inputs_needed) +
                                     " (sequencer_config::sensor_inputs, one generator channel "
                                     "per input)");
            check_route(cfg.sensor_inputs[static_cast<std::size_t>(in)],
                        "sensor input " + std::to_string(in));
            const auto [it, fresh] = plane_of_sensor.emplace(s.sensor, s.plane);
            if (!fresh && it->second != s.plane)
                throw sequence_error(
                    "capture: layout \"" + layout + "\" exposes subframe " + std::to_string(j) +
                    " (plane " + std::to_string(s.plane) + ") together with a subframe of plane " +
                    std::to_string(it->second) + " on sensor " + std::to_string(s.sensor) +
                    "; one exposure of a sensor records one plane, so its "
                    "arrange() must give them different slots");
        }
    }
    double tau = std::chrono::duration<double>(cfg.settle).count();
    if (cfg.align_to_beat && plan.offset() != 0) {
        const double q = T / static_cast<double>(std::llabs(plan.offset()));
        tau = std::ceil(tau / q - 1e-9) * q;
    }

    // --- the sequence -----------------------------------------------------------
    acquired_capture out;
    out.log.tau_s = tau;
    for (auto* g : rig.generators)
        if (g) out.log.generators.push_back(g->describe());
    camera_guard guard;
    for (int s : sensors) {
        camera* c = rig.cameras[static_cast<std::size_t>(s)];
        out.log.cameras.push_back(c->describe());
        c->open();
        c->set_exposure(T);
        c->start();
        guard.started.push_back(c);
    }
    const std::size_t plane_size =
        static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    capture& cap = out.cap;
    cap.raw = raw_planes{planes, height, width, std::vector<float>(plane_size * planes, 0.0f)};
    std::vector<float> intensity(plane_size * planes, 0.0f);
    bool all_intensity = true;
    std::vector<subframe> measured = subframes;
    host_clock::time_point first_sync{};

    for (std::size_t i = 0; i < groups.size(); ++i) {
        const auto& g = groups[i];
        std::map<std::size_t, std::vector<channel_program>> programs;
        std::set<std::pair<std::size_t, int>> outputs;
        const auto add = [&](const output_route& r, const sine_setting& s, const std::string& what,
                             bool whole_periods = true) {
            if (!outputs.insert({r.generator, r.channel}).second)
                throw sequence_error(
                    "capture: " + what + " and another signal are both routed to generator " +
                    std::to_string(r.generator) + " channel " + std::to_string(r.channel));
            programs[r.generator].push_back({r.channel, s, whole_periods});
        };
        // The capture's time axis runs on from the first sync, but every sync
        // restarts the channels: a sensor frequency that does not make whole
        // periods per exposure (a calibration sweep's offset) lags by
        // restart_lag_rad. With a simulated clock the lag is known before
        // programming and the phase is programmed ahead by it, so the signal
        // is the free-running cos(2 pi f t + psi) the subframe describes; with
        // the host clock it is known after the sync, and the subframe's
        // phase in meta.json is corrected by it instead.
        const auto whole_exposures = [&](double since) {
            return static_cast<long long>(std::llround(since / T));
        };
        const long long planned_n =
            cfg.simulated_spacing_s
                ? whole_exposures(static_cast<double>(i) * *cfg.simulated_spacing_s)
                : 0;
        const auto& il = cfg.illumination;
        add(il, {plan.illumination_hz(), il.amplitude_vpp, il.offset_v, 0.0}, "the illumination");
        for (int j : g) {
            const auto& s = subframes[static_cast<std::size_t>(j)];
            const auto& r = cfg.sensor_inputs[static_cast<std::size_t>(input_of(j))];
            const double lead = restart_lag_rad(s.sensor_frequency_hz, T, planned_n);
            add(r,
                {s.sensor_frequency_hz, r.amplitude_vpp, r.offset_v,
                 lead == 0.0 ? s.phase_rad : wrap_turn(s.phase_rad + lead)},
                "subframe " + std::to_string(j), !cfg.off_plan_sensor_frequencies);
        }
        for (auto& [gen, p] : programs)
            rig.generators[gen]->program(p, T);
        host_clock::time_point origin{};
        bool have_origin = false;
        for (auto& [gen, p] : programs) {
            rig.generators[gen]->sync_phase();
            if (!have_origin) origin = host_clock::now(), have_origin = true;
        }
        if (i == 0) first_sync = origin;
        const double since_first = cfg.simulated_spacing_s
                                       ? static_cast<double>(i) * *cfg.simulated_spacing_s
                                       : seconds_between(first_sync, origin);
        const long long n_i = whole_exposures(since_first);
        const double shift = static_cast<double>(n_i) * T;
        exposure_request req;
        req.planned_start_s = tau;
        req.phase_origin = origin;
        req.index = static_cast<int>(i);
        std::set<int> group_sensors;
        for (int j : g) {
            subframe s = subframes[static_cast<std::size_t>(j)];
            s.start_s = shift + tau;
            if (!cfg.simulated_spacing_s) {
                const double lag = restart_lag_rad(s.sensor_frequency_hz, T, n_i);
                if (lag != 0.0) s.phase_rad = wrap_turn(s.phase_rad - lag);
                measured[static_cast<std::size_t>(j)].phase_rad = s.phase_rad;
            }
            req.subframes.push_back(s);
            group_sensors.insert(s.sensor);
        }
        if (!cfg.simulated_spacing_s)
            std::this_thread::sleep_until(origin + std::chrono::duration_cast<host_clock::duration>(
                                                       std::chrono::duration<double>(tau)));
        for (int s : group_sensors)
            rig.cameras[static_cast<std::size_t>(s)]->trigger(req);
        for (int s : group_sensors) {
            camera* c = rig.cameras[static_cast<std::size_t>(s)];
            const frame f = c->read_frame(cfg.frame_timeout);
            if (f.width() != width || f.height() != height ||
                f.difference_e.pixels.size() != plane_size)
                throw camera_error(camera_error::kind::bad_frame,
                                   c->describe() + ": delivered a " + std::to_string(f.width()) +
                                       " x " + std::to_string(f.height()) + " frame, expected " +
                                       std::to_string(width) + " x " + std::to_string(height));
            // A camera without A + B (or with a plane of another size) leaves the
            // capture without intensity planes.
            const bool with_intensity = f.intensity_e.width == width &&
                                        f.intensity_e.height == height &&
                                        f.intensity_e.pixels.size() == plane_size;
            all_intensity = all_intensity && with_intensity;
            for (int j : g) {
                auto& m = measured[static_cast<std::size_t>(j)];
                if (m.sensor != s) continue;
                m.start_s = shift + f.start_s;
                std::copy(f.difference_e.pixels.begin(), f.difference_e.pixels.end(),
                          cap.raw.plane(m.plane));
                if (with_intensity)
                    std::copy(f.intensity_e.pixels.begin(), f.intensity_e.pixels.end(),
                              intensity.begin() +
                                  static_cast<std::ptrdiff_t>(plane_size * m.plane));
            }
            out.log.host_start_s.push_back(seconds_between(first_sync, origin) + f.start_s);
        }
        out.log.host_sync_s.push_back(seconds_between(first_sync, origin));
    }

    capture_meta& m = cap.meta;
    m.width = width;
    m.height = height;
    m.exposure_s = T;
    m.illumination_hz = plan.illumination_hz();
    m.illumination_harmonics = cfg.illumination_harmonics;
    m.sensor_harmonics = cfg.sensor_harmonics;
    m.layout = layout;
    m.subframes = measured;
    m.reference_time_s = measured.front().start_s;
    for (const auto& s : measured)
        m.reference_time_s = std::min(m.reference_time_s, s.start_s);
    m.camera = cfg.camera_intrinsics;
    // a second sensor needs the map from its pixels to sensor 0's
    if (arranged.sensors() > 1 || sensors_needed > 1)
        m.registration = cfg.registration.value_or(affine2{});
    if (all_intensity) cap.intensity = raw_planes{planes, height, width, std::move(intensity)};
    // The sensor's noise as the (first) camera describes it: documented keys only.
    const sensor_noise noise = first->noise();
    m.read_noise_e = noise.read_noise_e;
    m.adc_step_e = noise.adc_step_e;
    m.dark_current_e_per_s = noise.dark_current_e_per_s;
    m.full_well_e = noise.full_well_e;
    m.noise_free = noise.noise_free;
    return out;
}

} // namespace dtof::drivers
