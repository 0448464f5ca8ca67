// dtof compare-layouts: one scene through several sensor layouts, compared
// (dtof/sim/layout_comparison.hpp): parse, call, write, print.
#include <cmath>
#include <cstdio>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dtof/io/layout_comparison.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/sim/layout_comparison.hpp"
#include "dtof/sim/presets.hpp"
#include "dtof/sim/scenes.hpp"

namespace dtof::tool {

namespace {

std::vector<std::string> parse_layouts(const std::string& text) {
    std::vector<std::string> names;
    std::set<std::string> seen;
    std::size_t at = 0;
    const auto known = layout_registry::global().names();
    std::string known_list;
    for (const auto& k : known)
        known_list += (known_list.empty() ? "" : ", ") + k;
    while (true) {
        const std::size_t comma = text.find(',', at);
        std::string name =
            text.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
        while (!name.empty() && name.front() == ' ')
            name.erase(name.begin());
        while (!name.empty() && name.back() == ' ')
            name.pop_back();
        if (name.empty())
            throw usage_error("--layouts: an empty layout name in \"" + text +
                              "\" (a comma-separated list, e.g. sequential,checkerboard); "
                              "known: " +
                              known_list);
        if (!layout_registry::global().contains(name))
            throw usage_error("--layouts: unknown layout \"" + name + "\"; known: " + known_list);
        if (!seen.insert(name).second)
            throw usage_error("--layouts: \"" + name + "\" is named twice");
        names.push_back(name);
        if (comma == std::string::npos) break;
        at = comma + 1;
    }
    return names;
}

std::string num(double v, const char* fmt = "%.3g") {
    if (std::isnan(v)) return "nan";
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v);
    return buf;
}

struct table {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
    void add(std::vector<std::string> r) { rows.push_back(std::move(r)); }
    void print(std::ostream& out) const {
        std::vector<std::size_t> w(header.size(), 0);
        auto widen = [&](const std::vector<std::string>& r) {
            for (std::size_t i = 0; i < r.size() && i < w.size(); ++i)
                w[i] = std::max(w[i], r[i].size());
        };
        widen(header);
        for (const auto& r : rows)
            widen(r);
        auto line = [&](const std::vector<std::string>& r) {
            std::string s;
            for (std::size_t i = 0; i < r.size(); ++i) {
                const std::string pad(w[i] - r[i].size(), ' ');
                s += i == 0 ? r[i] + pad : "  " + pad + r[i];
            }
            while (!s.empty() && s.back() == ' ')
                s.pop_back();
            out << s << '\n';
        };
        line(header);
        for (const auto& r : rows)
            line(r);
    }
};

void print_table(std::ostream& out, const sim::layout_comparison& c) {
    table t;
    t.header.push_back("");
    for (const auto& l : c.layouts)
        t.header.push_back(l.layout);
    auto row = [&](const std::string& label, auto cell) {
        std::vector<std::string> r{label};
        for (const auto& l : c.layouts)
            r.push_back(cell(l));
        t.add(std::move(r));
    };
    using report = sim::layout_report;
    row("capture time (first slot start to last slot end)",
        [](const report& l) { return num(l.capture_time_s * 1e3) + " ms"; });
    row("exposure slots, starts", [](const report& l) {
        std::string s = std::to_string(l.slot_starts_s.size()) + " at";
        for (std::size_t i = 0; i < l.slot_starts_s.size(); ++i)
            s += (i ? ", " : " ") + num(l.slot_starts_s[i] * 1e3);
        return s + " ms";
    });
    row("estimator", [](const report& l) { return l.estimator; });
    row("valid, of all pixels", [](const report& l) {
        return num(100 * l.valid_fraction, "%.1f") + " % of " + std::to_string(l.pixels);
    });
    for (int k = 1; k < pixel_reason_count; ++k) {
        const auto kz = static_cast<std::size_t>(k);
        bool any = false;
        for (const auto& l : c.layouts)
            any = any || l.reasons[kz] > 0;
        if (!any) continue;
        row("  invalid: " + std::string(to_string(static_cast<pixel_reason>(k))),
            [kz](const report& l) { return std::to_string(l.reasons[kz]) + " px"; });
    }
    auto set_rows = [&](const char* title, auto pick, bool crlb) {
        row(title, [&](const report& l) {
            const auto& e = pick(l.velocity);
            return std::to_string(e.valid) + " of " + std::to_string(e.pixels) + " px";
        });
        for (int q = 0; q < 2; ++q) {
            const char* unit = q == 0 ? " m/s" : " m";
            const std::string name = q == 0 ? "velocity" : "depth";
            row("  " + name + (crlb ? " RMSE / sigma / CRLB" : " RMSE / sigma"),
                [&](const report& l) {
                    const auto& e = pick(q == 0 ? l.velocity : l.depth);
                    return num(e.rmse) + " / " + num(e.median_sigma) +
                           (crlb ? " / " + num(e.median_crlb) : std::string()) + unit;
                });
            if (crlb)
                row("  " + name + " std(z)", [&](const report& l) {
                    return num((q == 0 ? l.velocity : l.depth).interior.z_std);
                });
        }
    };
    set_rows(
        "interior pixels (valid of set)",
        [](const sim::quantity_report& q) -> const sim::set_errors& { return q.interior; }, true);
    set_rows(
        "steady pixels (valid of set)",
        [](const sim::quantity_report& q) -> const sim::set_errors& { return q.steady; }, false);
    set_rows(
        "swept pixels, own (valid of set)",
        [](const sim::quantity_report& q) -> const sim::set_errors& { return q.swept; }, false);
    set_rows(
        "swept in any layout (valid of set)",
        [](const sim::quantity_report& q) -> const sim::set_errors& { return q.swept_any; }, false);
    row("unambiguous velocity range",
        [](const report& l) { return "+-" + num(l.velocity_range_mps, "%.0f") + " m/s"; });
    row("unambiguous depth range", [](const report& l) { return num(l.depth_range_m) + " m"; });
    row("wraps, of valid steady: velocity / depth", [](const report& l) {
        return num(100 * l.velocity.wrap_fraction, "%.1f") + " / " +
               num(100 * l.depth.wrap_fraction, "%.1f") + " %";
    });
    row("ESF 10-90 % width across the edge: velocity",
        [](const report& l) { return num(l.velocity.esf.width_px) + " px"; });
    row("ESF 10-90 % width across the edge: depth",
        [](const report& l) { return num(l.depth.esf.width_px) + " px"; });
    t.print(out);
    out << "(sigma: the estimator's median predicted 1-sigma; CRLB: the median Cramer-Rao bound "
           "of the pixels' demultiplexed measurements; std(z): RMS of error / sigma, 1 when "
           "sigma is right; pixel sets and columns: docs/layouts.md, \"Comparing designs\")\n";
    for (const auto& l : c.layouts)
        for (const auto* q : {&l.velocity, &l.depth})
            if (!q->esf.measured)
                out << "note: " << l.layout << ", " << (q == &l.velocity ? "velocity" : "depth")
                    << " edge spread not measured: " << q->esf.why_not << '\n';
}

} // namespace

int run_compare(const compare_args& a, std::ostream& out, std::ostream& err) {
    (void)err;
    const std::vector<std::string> layouts = parse_layouts(a.layouts);
    if (a.supersampling < 1 || a.supersampling > 16)
        throw usage_error("--supersampling must be 1 to 16 rays per pixel side, got " +
                          std::to_string(a.supersampling));
    if (a.spacing_s && !(*a.spacing_s > 0 && std::isfinite(*a.spacing_s)))
        throw usage_error("--spacing must be a positive number of seconds, got " +
                          num(*a.spacing_s));
    if (a.photons && !(*a.photons > 0 && std::isfinite(*a.photons)))
        throw usage_error("--photons must be a positive number of photons per exposure, got " +
                          num(*a.photons));
    if (!(a.max_speed_mps > 0 && std::isfinite(a.max_speed_mps)))
        throw usage_error("--max-speed must be a positive number of m/s, got " +
                          num(a.max_speed_mps));
    if (!(a.min_snr >= 0 && std::isfinite(a.min_snr)))
        throw usage_error("--min-snr must be >= 0 noise sigmas, got " + num(a.min_snr));
    if (a.threads < 0)
        throw usage_error("--threads must be >= 0, got " + std::to_string(a.threads));

    sim::layout_comparison_request q;
    sim::camera_preset preset;
    try {
        preset = sim::preset(a.preset);
        q.sc = sim::make_scene(a.scene);
        q.capture.subframes = sim::plan_kind_of(a.plan);
        q.reconstruct.estimator = estimator_of(a.estimator);
    } catch (const domain_error& e) {
        throw usage_error(e.what());
    }
    frequency_plan plan;
    try {
        plan = make_plan(a.frequency_hz.value_or(preset.frequency_hz),
                         a.exposure_s.value_or(preset.exposure_s));
    } catch (const plan_error& e) {
        throw usage_error(e.what());
    }
    q.dev = sim::device{preset.camera, preset.sensor, preset.light};
    q.dev.light.inverse_square_falloff = !a.no_falloff;
    try {
        if (a.full_well_e) sim::set_full_well(q.dev.sensor, *a.full_well_e);
    } catch (const domain_error& e) {
        throw usage_error(std::string("--full-well: ") + e.what());
    }
    if (a.photons) q.dev.light.photons_per_s_at_1m = *a.photons / plan.exposure_s();
    q.capture.plan = plan;
    q.capture.width = preset.camera.width;
    q.capture.height = preset.camera.height;
    q.capture.camera = preset.camera.intrinsics;
    // keep the preset's spacing in exposures when the exposure is changed
    q.capture.timing.spacing_s =
        a.spacing_s.value_or(preset.subframe_spacing_s * plan.exposure_s() / preset.exposure_s);
    q.layouts = layouts;
    q.render.supersampling = a.supersampling;
    q.render.seed = a.seed;
    q.reconstruct.max_speed_mps = a.max_speed_mps;
    q.reconstruct.min_snr = a.min_snr;
    q.reconstruct.threads = a.threads;

    // refuse an output that cannot be replaced before the work
    io::check_writable_folder(a.out, io::comparison_folder_policy());

    const sim::layout_comparison c = sim::compare_layouts(q);

    const double photons = q.dev.light.photons_per_s_at_1m * plan.exposure_s();
    const nlohmann::json settings = {{"scene", a.scene},
                                     {"preset", a.preset},
                                     {"width", q.capture.width},
                                     {"height", q.capture.height},
                                     {"plan", a.plan},
                                     {"layouts", layouts},
                                     {"illumination_hz", plan.illumination_hz()},
                                     {"heterodyne_hz", plan.heterodyne_hz()},
                                     {"exposure_s", plan.exposure_s()},
                                     {"spacing_s", q.capture.timing.spacing_s},
                                     {"photons_per_exposure_at_1m", photons},
                                     {"full_well_e", q.dev.sensor.full_well_e},
                                     {"falloff", !a.no_falloff},
                                     {"seed", a.seed},
                                     {"supersampling", a.supersampling},
                                     {"estimator", a.estimator},
                                     {"max_speed_mps", a.max_speed_mps},
                                     {"min_snr", a.min_snr},
                                     {"interior_margin_px", q.interior_margin_px}};
    io::write_layout_comparison(a.out, c, settings);

    out << "scene " << a.scene << ", " << a.preset << " " << q.capture.width << " x "
        << q.capture.height << ", plan " << a.plan
        << " (f_g = " << num(plan.illumination_hz() / 1e6)
        << " MHz, T = " << num(plan.exposure_s() * 1e3) << " ms), slot spacing "
        << num(q.capture.timing.spacing_s * 1e3) << " ms, light " << num(photons)
        << " photons per exposure from white at 1 m, full well " << num(q.dev.sensor.full_well_e)
        << " e, seed " << a.seed << "\n";
    if (c.edge)
        out << "edge: x = " << num(c.edge->x0) << " + " << num(c.edge->slope) << " y px ("
            << num(c.edge->angle_rad() * 180 / pi) << " deg from vertical, rows "
            << c.edge->first_row << " to " << c.edge->last_row << ")\n";
    else
        out << "edge: none found (the scene has no near-vertical depth edge): no edge spread\n";
    print_table(out, c);
    out << "wrote " << a.out << ": comparison.json, comparison.csv, sheet.png\n";
    return 0;
}

} // namespace dtof::tool
