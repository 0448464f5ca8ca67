#pragma once
// The calibration folder (docs/calibration.md, "The calibration folder"):
// calibration.json (the format, the method, the plan it belongs to, the date,
// the rig's parameters, the paper's static tables, the sweep's steps and the
// residuals) and float32 maps [height, width]: fixed_pattern_rad.npy,
// residual_rms_e.npy, and for the paper method phase_polynomial.npy
// [degree + 1, height, width] and doppler_gain.npy. Written atomically; read
// strictly: every problem is an io_error naming the file and the key.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "../calibrate/calibration.hpp"
#include "../core/constants.hpp"
#include "atomic_folder.hpp"
#include "capture.hpp"
#include "error.hpp"
#include "file.hpp"
#include "meta_json.hpp"
#include "npy.hpp"

namespace dtof::io {

inline constexpr std::string_view calibration_format_name = "dtof-calibration";
inline constexpr int calibration_format_version = 1;
inline constexpr const char* calibration_file = "calibration.json";
inline constexpr const char* fixed_pattern_file = "fixed_pattern_rad.npy";
inline constexpr const char* residual_rms_file = "residual_rms_e.npy";
inline constexpr const char* phase_polynomial_file = "phase_polynomial.npy";
inline constexpr const char* doppler_gain_file = "doppler_gain.npy";

namespace detail {

/// A number that may be NaN (written as null, read back as NaN).
inline nlohmann::json number_or_null(double x) {
    return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

inline nlohmann::json calibration_to_json(const calibration& c) {
    using nlohmann::json;
    json doc = json::object();
    doc["format"] = calibration_format_name;
    doc["version"] = c.version;
    doc["method"] = to_string(c.method);
    doc["created_utc"] = c.created_utc;
    json subs = json::array();
    for (const auto& s : c.plan.subframes)
        subs.push_back(subframe_to_json(s));
    doc["plan"] = {{"width", c.plan.width},           {"height", c.plan.height},
                   {"layout", c.plan.layout},         {"illumination_hz", c.plan.illumination_hz},
                   {"exposure_s", c.plan.exposure_s}, {"reference_time_s", c.plan.reference_time_s},
                   {"subframes", std::move(subs)}};
    doc["rig"] = {{"correlation_harmonics", harmonics_to_json(c.rig.correlation_harmonics)},
                  {"exposure_s", c.rig.exposure_s},
                  {"reference_leak", harmonics_to_json(c.rig.reference_leak)}};
    if (c.method == calibration_method::paper) {
        json tables = json::array();
        for (const auto& t : c.paper.static_offsets)
            tables.push_back({{"subframe", t.subframe}, {"per_magnitude", t.per_magnitude}});
        doc["paper"] = {{"static_offsets", std::move(tables)},
                        {"polynomial_degree", c.paper.phase_polynomial.planes - 1}};
    }
    json steps = json::array();
    for (const auto& s : c.steps)
        steps.push_back(
            {{"phase_offset_rad", s.phase_offset_rad},
             {"frequency_offset_hz", s.frequency_offset_hz},
             {"depth_rms_m", number_or_null(s.depth_rms_m)},
             {"velocity_rms_mps", number_or_null(s.velocity_rms_mps)},
             {"uncalibrated_depth_rms_m", number_or_null(s.uncalibrated_depth_rms_m)},
             {"uncalibrated_velocity_rms_mps", number_or_null(s.uncalibrated_velocity_rms_mps)}});
    doc["steps"] = std::move(steps);
    const auto& r = c.residuals;
    doc["residuals"] = {{"normalised_rms", number_or_null(r.normalised_rms)},
                        {"rms_e", r.rms_e},
                        {"readings", r.readings},
                        {"pixels", r.pixels}};
    return doc;
}

/// A member that is a finite number or null (NaN); `sign` applies to numbers.
inline std::optional<double> number_or_nan(const fields& f, std::string_view k,
                                           fields::sign s = fields::sign::non_negative,
                                           const char* unit = "") {
    const auto* v = f.find(k);
    if (v && v->is_null()) return std::numeric_limits<double>::quiet_NaN();
    return f.number(k, true, s, unit);
}

/// An array member; problems reported, nullptr if it is not one.
inline const nlohmann::json* array_member(const fields& f, std::string_view k, bool non_empty,
                                          const char* expected) {
    const auto* v = f.get(k, true, expected);
    if (!v) return nullptr;
    if (!v->is_array() || (non_empty && v->empty())) {
        f.problems().add(f.key(k), std::string("must be ") + expected + ", got " + brief(*v));
        return nullptr;
    }
    return v;
}

inline const nlohmann::json* object_member(const fields& f, std::string_view k,
                                           const char* expected) {
    const auto* v = f.get(k, true, expected);
    if (!v) return nullptr;
    if (!v->is_object()) {
        f.problems().add(f.key(k), std::string("must be ") + expected + ", got " + json_kind(*v));
        return nullptr;
    }
    return v;
}

/// A parsed calibration.json: everything but the maps, and the polynomial
/// degree it announces (paper method).
struct calibration_document {
    calibration cal;
    int polynomial_degree = -1;
};

inline calibration_document parse_calibration_json(const nlohmann::json& doc, problem_list& p) {
    calibration_document out;
    calibration& c = out.cal;
    if (!doc.is_object()) {
        p.add("", std::string("the document must be a JSON object, got ") + json_kind(doc));
        return out;
    }
    const fields f(p, doc, "");
    if (const auto name = f.string("format", true, "\"dtof-calibration\"");
        name && *name != calibration_format_name)
        p.add("format", "must be \"dtof-calibration\", got " + json_quoted(*name));
    if (const auto* v = f.get("version", true, "the integer 1")) {
        if (!v->is_number_integer() || v->get<long long>() < 1)
            p.add("version", "must be the integer 1, got " + brief(*v));
        else if (v->get<long long>() > calibration_format_version)
            p.add("version", "is " + brief(*v) + ": written by a newer dtof (this one reads " +
                                 "version " + std::to_string(calibration_format_version) + ")");
        else
            c.version = static_cast<int>(v->get<long long>());
    }
    if (const auto m = f.string("method", true, "\"rig_model\" or \"paper\"")) {
        if (*m == "rig_model")
            c.method = calibration_method::rig_model;
        else if (*m == "paper")
            c.method = calibration_method::paper;
        else
            p.add("method", "must be \"rig_model\" or \"paper\", got " + json_quoted(*m));
    }
    if (const auto t = f.string("created_utc", true, "an ISO 8601 UTC time")) c.created_utc = *t;

    if (const auto* plan = object_member(f, "plan", "an object (width, height, layout, ...)")) {
        const fields fp(p, *plan, "plan.");
        auto& pl = c.plan;
        if (auto w = fp.integer("width", true, 1, 1 << 20, "a positive integer [pixels]"))
            pl.width = static_cast<int>(*w);
        if (auto h = fp.integer("height", true, 1, 1 << 20, "a positive integer [pixels]"))
            pl.height = static_cast<int>(*h);
        if (auto l = fp.string("layout", true, "a layout name such as \"sequential\"")) {
            if (l->empty())
                p.add("plan.layout", "must be a layout name, got \"\"");
            else
                pl.layout = *l;
        }
        if (auto x = fp.number("illumination_hz", true, fields::sign::positive, "Hz"))
            pl.illumination_hz = *x;
        if (auto x = fp.number("exposure_s", true, fields::sign::positive, "s")) pl.exposure_s = *x;
        if (auto x = fp.number("reference_time_s", true, fields::sign::any, "s"))
            pl.reference_time_s = *x;
        if (const auto* subs =
                array_member(fp, "subframes", true, "a non-empty array of subframe objects"))
            for (std::size_t j = 0; j < subs->size(); ++j) {
                const std::string base = "plan.subframes[" + std::to_string(j) + "]";
                if (!(*subs)[j].is_object())
                    p.add(base, std::string("must be an object, got ") + json_kind((*subs)[j]));
                else
                    pl.subframes.push_back(parse_subframe(p, (*subs)[j], base));
            }
    }

    if (const auto* rig =
            object_member(f, "rig", "an object (correlation_harmonics, exposure_s)")) {
        const fields fr(p, *rig, "rig.");
        if (!fr.find("correlation_harmonics"))
            p.add("rig.correlation_harmonics",
                  "is missing (expected a non-empty array of [amplitude, phase_rad] pairs)");
        else if (auto h = parse_harmonics(fr, "correlation_harmonics"))
            c.rig.correlation_harmonics = *h;
        // May be empty: no static offset determined.
        if (const auto* leak = array_member(fr, "reference_leak", false,
                                            "an array of [amplitude, phase_rad] pairs"))
            if (!leak->empty())
                if (auto h = parse_harmonics(fr, "reference_leak")) c.rig.reference_leak = *h;
        // The paper method need not determine the exposure (0 then).
        if (auto x =
                fr.number("exposure_s", true,
                          c.method == calibration_method::rig_model ? fields::sign::positive
                                                                    : fields::sign::non_negative,
                          "s"))
            c.rig.exposure_s = *x;
    }

    if (c.method == calibration_method::paper) {
        if (const auto* paper =
                object_member(f, "paper", "an object (static_offsets, polynomial_degree)")) {
            const fields fq(p, *paper, "paper.");
            if (auto d = fq.integer("polynomial_degree", true, 0, 64, "an integer from 0 to 64"))
                out.polynomial_degree = static_cast<int>(*d);
            if (const auto* tables = array_member(fq, "static_offsets", false,
                                                  "an array of {subframe, per_magnitude}"))
                for (std::size_t i = 0; i < tables->size(); ++i) {
                    const std::string base = "paper.static_offsets[" + std::to_string(i) + "]";
                    const auto& t = (*tables)[i];
                    if (!t.is_object()) {
                        p.add(base, std::string("must be an object, got ") + json_kind(t));
                        continue;
                    }
                    const fields ft(p, t, base + ".");
                    paper_parameters::static_table table;
                    const long long last =
                        std::max<long long>(0, static_cast<long long>(c.plan.subframes.size()) - 1);
                    if (auto j = ft.integer("subframe", true, 0, last,
                                            "the index of a subframe of the plan"))
                        table.subframe = static_cast<int>(*j);
                    if (const auto* vals = array_member(ft, "per_magnitude", true,
                                                        "a non-empty array of finite numbers"))
                        for (std::size_t k = 0; k < vals->size(); ++k) {
                            const auto x = ft.number_value(
                                (*vals)[k], base + ".per_magnitude[" + std::to_string(k) + "]",
                                fields::sign::any, "a finite number");
                            table.per_magnitude.push_back(x.value_or(0.0));
                        }
                    c.paper.static_offsets.push_back(std::move(table));
                }
        }
    }

    if (const auto* steps = array_member(f, "steps", false, "an array of step objects"))
        for (std::size_t i = 0; i < steps->size(); ++i) {
            const std::string base = "steps[" + std::to_string(i) + "]";
            const auto& so = (*steps)[i];
            if (!so.is_object()) {
                p.add(base, std::string("must be an object, got ") + json_kind(so));
                continue;
            }
            const fields fs(p, so, base + ".");
            calibration_step s;
            s.phase_offset_rad =
                fs.number("phase_offset_rad", true, fields::sign::any, "rad").value_or(0.0);
            s.frequency_offset_hz =
                fs.number("frequency_offset_hz", true, fields::sign::any, "Hz").value_or(0.0);
            using sg = fields::sign;
            s.depth_rms_m = number_or_nan(fs, "depth_rms_m", sg::non_negative, "m").value_or(0.0);
            s.velocity_rms_mps =
                number_or_nan(fs, "velocity_rms_mps", sg::non_negative, "m/s").value_or(0.0);
            s.uncalibrated_depth_rms_m =
                number_or_nan(fs, "uncalibrated_depth_rms_m", sg::non_negative, "m").value_or(0.0);
            s.uncalibrated_velocity_rms_mps =
                number_or_nan(fs, "uncalibrated_velocity_rms_mps", sg::non_negative, "m/s")
                    .value_or(0.0);
            c.steps.push_back(s);
        }

    if (const auto* res =
            object_member(f, "residuals", "an object (normalised_rms, rms_e, readings, pixels)")) {
        const fields fr(p, *res, "residuals.");
        auto& r = c.residuals;
        r.normalised_rms = number_or_nan(fr, "normalised_rms").value_or(0.0);
        r.rms_e = fr.number("rms_e", true, fields::sign::non_negative, "electrons").value_or(0.0);
        const long long most = 1LL << 62;
        if (auto n = fr.integer("readings", true, 0, most, "a non-negative integer"))
            r.readings = static_cast<std::size_t>(*n);
        if (auto n = fr.integer("pixels", true, 0, most, "a non-negative integer"))
            r.pixels = static_cast<std::size_t>(*n);
    }
    return out;
}

/// What a calibration map may hold besides finite numbers.
struct map_rules {
    bool nan_anywhere = true;  ///< NaN: the pixel is not calibrated
    bool non_negative = false; ///< finite values must be >= 0
};

/// Checks the values of a float32 map of planes of `width` x `height`: no
/// infinity; NaN only where `rules` allow it (else only where the fixed
/// pattern is NaN, a pixel the sweep did not calibrate); no negative value
/// where refused. `name` is the file, for messages.
inline void check_map_values(const std::string& name, std::span<const float> values, int width,
                             int height, std::span<const float> fixed_pattern,
                             const map_rules& rules) {
    const std::size_t plane = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    for (std::size_t i = 0; i < values.size(); ++i) {
        const float x = values[i];
        const std::size_t px = i % plane;
        const char* what = nullptr;
        if (std::isinf(x))
            what = "is infinite";
        else if (std::isnan(x) && !rules.nan_anywhere && px < fixed_pattern.size() &&
                 !std::isnan(fixed_pattern[px]))
            what = "is NaN where fixed_pattern_rad.npy calibrates the pixel";
        else if (rules.non_negative && x < 0)
            what = "is negative";
        if (!what) continue;
        char where[96];
        if (values.size() > plane)
            std::snprintf(where, sizeof where, "the value at [%zu, %zu, %zu]", i / plane,
                          px / static_cast<std::size_t>(width),
                          px % static_cast<std::size_t>(width));
        else
            std::snprintf(where, sizeof where, "the value at [%zu, %zu] (row, column)",
                          px / static_cast<std::size_t>(width),
                          px % static_cast<std::size_t>(width));
        throw io_error(name + ": " + where + " " + what);
    }
}

/// Checks the maps of `c` against its plan and method; `folder` names the
/// files in messages.
inline void check_calibration_maps(const std::filesystem::path& folder, const calibration& c) {
    const int w = c.plan.width, h = c.plan.height;
    auto name = [&](const char* file) { return (folder / file).string(); };
    check_map(name(fixed_pattern_file), "the fixed pattern", c.fixed_pattern_rad, w, h, true);
    check_map_values(name(fixed_pattern_file), c.fixed_pattern_rad.pixels, w, h, {}, {});
    check_map(name(residual_rms_file), "the residual RMS map", c.residuals.rms_map, w, h, true);
    check_map_values(name(residual_rms_file), c.residuals.rms_map.pixels, w, h, {}, {true, true});
    if (c.method != calibration_method::paper) return;
    const auto& poly = c.paper.phase_polynomial;
    const std::size_t plane = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    if (poly.planes < 1 || poly.height != h || poly.width != w ||
        poly.pixels.size() != static_cast<std::size_t>(std::max(poly.planes, 0)) * plane)
        throw io_error(name(phase_polynomial_file) + ": the phase polynomial is " +
                       std::to_string(poly.planes) + " x " + std::to_string(poly.height) + " x " +
                       std::to_string(poly.width) + " with " + std::to_string(poly.pixels.size()) +
                       " values, expected (degree + 1) x " + std::to_string(h) + " x " +
                       std::to_string(w));
    const std::span<const float> fixed(c.fixed_pattern_rad.pixels);
    check_map_values(name(phase_polynomial_file), poly.pixels, w, h, fixed, {false, false});
    check_map(name(doppler_gain_file), "the Doppler gain", c.paper.doppler_gain, w, h, true);
    check_map_values(name(doppler_gain_file), c.paper.doppler_gain.pixels, w, h, fixed,
                     {false, false});
}

/// Reads a float32 map [height, width] of the calibration folder.
inline image_buffer<float> read_calibration_map(const std::filesystem::path& path, int width,
                                                int height) {
    auto a =
        read_npy<float>(path, {static_cast<std::size_t>(height), static_cast<std::size_t>(width)});
    return image_buffer<float>(width, height, std::move(a.data));
}

} // namespace detail

/// Writes `cal` as a calibration folder, atomically (write_folder_atomically):
/// calibration.json, fixed_pattern_rad.npy and residual_rms_e.npy, and for
/// the paper method phase_polynomial.npy and doppler_gain.npy. Everything is
/// checked as read_calibration would check it before anything is written.
/// An existing folder is replaced only with `overwrite`, and only if it is a
/// calibration folder (has calibration.json) or empty.
inline void write_calibration(const std::filesystem::path& dir, const calibration& cal,
                              bool overwrite = false) {
    const auto json_path = dir / calibration_file;
    const nlohmann::json doc = detail::calibration_to_json(cal);
    {
        problem_list p(json_path.string() + " (to be written)", false);
        (void)detail::parse_calibration_json(doc, p);
    }
    detail::check_calibration_maps(dir, cal);
    const std::string text = detail::dump_json(doc, json_path.string());
    const std::vector<std::size_t> hw{static_cast<std::size_t>(cal.plan.height),
                                      static_cast<std::size_t>(cal.plan.width)};
    write_folder_atomically(
        dir,
        [&](const std::filesystem::path& staging) {
            auto put = [&](const char* file, std::span<const std::size_t> shape,
                           const std::vector<float>& v) {
                detail::write_npy_file(staging / file, shape, std::span<const float>(v));
            };
            put(fixed_pattern_file, hw, cal.fixed_pattern_rad.pixels);
            put(residual_rms_file, hw, cal.residuals.rms_map.pixels);
            if (cal.method == calibration_method::paper) {
                const std::vector<std::size_t> dhw{
                    static_cast<std::size_t>(cal.paper.phase_polynomial.planes), hw[0], hw[1]};
                put(phase_polynomial_file, dhw, cal.paper.phase_polynomial.pixels);
                put(doppler_gain_file, hw, cal.paper.doppler_gain.pixels);
            }
            // Last: a folder with calibration.json is complete.
            write_file(staging / calibration_file, {text});
        },
        {overwrite, calibration_file, "calibration"});
}

/// Reads a calibration folder written by write_calibration (or by hand to
/// docs/calibration.md). Throws io_error naming the file, and the key, for a
/// missing or unreadable file, JSON that breaks the format (a missing key, a
/// wrong type, NaN where a number is required, another format or a newer
/// version), a map of another dtype or shape than the plan says, or values a
/// map may not hold.
inline calibration read_calibration(const std::filesystem::path& dir) {
    const auto json_path = dir / calibration_file;
    problem_list p(json_path.string(), false);
    std::string text;
    try {
        text = read_file(json_path);
    } catch (const io_error& e) {
        throw io_error(std::string(e.what()) + " (every calibration folder has " +
                       calibration_file + ")");
    }
    const auto doc = parse_meta_text(text, p);
    auto parsed = detail::parse_calibration_json(*doc, p);
    calibration c = std::move(parsed.cal);
    const int w = c.plan.width, h = c.plan.height;
    c.fixed_pattern_rad = detail::read_calibration_map(dir / fixed_pattern_file, w, h);
    c.residuals.rms_map = detail::read_calibration_map(dir / residual_rms_file, w, h);
    if (c.method == calibration_method::paper) {
        const auto degree = static_cast<std::size_t>(parsed.polynomial_degree);
        auto poly =
            read_npy<float>(dir / phase_polynomial_file,
                            {degree + 1, static_cast<std::size_t>(h), static_cast<std::size_t>(w)});
        c.paper.phase_polynomial =
            plane_stack<float>(static_cast<int>(degree + 1), h, w, std::move(poly.data));
        c.paper.doppler_gain = detail::read_calibration_map(dir / doppler_gain_file, w, h);
    }
    detail::check_calibration_maps(dir, c);
    return c;
}

/// What a calibration holds, for people (`dtof info`, `dtof calibrate`):
/// the method, the plan, the date, what was fitted, the sweep and the
/// residuals. Without `per_step`, the subframe and step tables are left out.
inline std::string describe_calibration(const calibration& c, bool per_step = true) {
    detail::text_lines line;
    std::string& out = line.text;
    const auto& pl = c.plan;
    line("calibration: method %s, created %s (format version %d)", to_string(c.method),
         c.created_utc.empty() ? "(no date)" : c.created_utc.c_str(), c.version);
    line("plan: %d x %d pixels, layout \"%s\", f_g = %.12g Hz, T = %.9g s (f_g T = %.6f), "
         "%zu subframes, depth at %.9g s",
         pl.width, pl.height, pl.layout.c_str(), pl.illumination_hz, pl.exposure_s,
         pl.illumination_hz * pl.exposure_s, pl.subframes.size(), pl.reference_time_s);
    if (per_step) {
        line("  %-3s %-5s %-6s %-6s %-22s %-12s %s", "#", "plane", "pixels", "sensor",
             "sensor f [Hz]", "phase [rad]", "start [s]");
        for (std::size_t j = 0; j < pl.subframes.size(); ++j) {
            const auto& s = pl.subframes[j];
            const char* px = detail::pixel_set_name(s.pixels);
            line("  %-3zu %-5d %-6s %-6d %-22.17g %-12.6f %.9g", j, s.plane, px, s.sensor,
                 s.sensor_frequency_hz, s.phase_rad, s.start_s);
        }
    }

    // What was fitted.
    if (c.method == calibration_method::rig_model) {
        out += "correlation harmonics (amplitude, phase relative to the fundamental):" +
               detail::harmonics_text(c.rig.correlation_harmonics) + "\n";
        const double rel = pl.exposure_s > 0 ? c.rig.exposure_s / pl.exposure_s - 1.0 : 0.0;
        line("exposure: %.12g s integrated, %+.3g (%+.4g ppm) relative to the programmed %.9g s",
             c.rig.exposure_s, rel, rel * 1e6, pl.exposure_s);
        if (c.rig.reference_leak.empty())
            line("reference leak (static offset): none");
        else
            out += "reference leak (static offset, per unit homodyne magnitude):" +
                   detail::harmonics_text(c.rig.reference_leak) + "\n";
    }
    auto range_of = [](std::span<const float> v, double& lo, double& hi, double& rms) {
        std::size_t n = 0, nan = 0;
        double sum2 = 0;
        lo = hi = std::numeric_limits<double>::quiet_NaN();
        for (float x : v) {
            if (std::isnan(x)) {
                ++nan;
                continue;
            }
            const double d = x;
            lo = n == 0 ? d : std::min(lo, d);
            hi = n == 0 ? d : std::max(hi, d);
            sum2 += d * d;
            ++n;
        }
        rms =
            n ? std::sqrt(sum2 / static_cast<double>(n)) : std::numeric_limits<double>::quiet_NaN();
        return nan;
    };
    double lo = 0, hi = 0, rms = 0;
    const std::size_t pixels = c.fixed_pattern_rad.pixels.size();
    const std::size_t nan = range_of(c.fixed_pattern_rad.pixels, lo, hi, rms);
    const double to_m = pl.illumination_hz > 0 ? speed_of_light / (4 * pi * pl.illumination_hz) : 0;
    line("fixed pattern: %.4g .. %.4g rad, RMS %.4g rad (%.4g mm of depth); %zu of %zu pixels NaN "
         "(not calibrated)",
         lo, hi, rms, rms * to_m * 1e3, nan, pixels);
    if (c.method == calibration_method::paper) {
        std::string t = "static offset tables:";
        if (c.paper.static_offsets.empty()) t += " none";
        for (const auto& tab : c.paper.static_offsets) {
            t += detail::text_lines::format(" subframe %d (%zu entries over [0, 2 pi))",
                                            tab.subframe, tab.per_magnitude.size());
        }
        out += t + "\n";
        line("phase polynomial: degree %d per pixel (true phase = sum c_i phi^i)",
             c.paper.phase_polynomial.planes - 1);
        double glo = 0, ghi = 0, grms = 0;
        const std::size_t gnan = range_of(c.paper.doppler_gain.pixels, glo, ghi, grms);
        line("Doppler gain (true / measured velocity): %.6g .. %.6g; %zu pixels NaN", glo, ghi,
             gnan);
    }

    // The sweep.
    auto distinct = [](std::vector<double> v, double tol) {
        std::sort(v.begin(), v.end());
        std::size_t n = 0;
        for (std::size_t i = 0; i < v.size(); ++i)
            if (i == 0 || v[i] - v[i - 1] > tol) ++n;
        return n;
    };
    std::vector<double> phases, freqs;
    for (const auto& s : c.steps) {
        phases.push_back(dtof::detail::wrap_turn(s.phase_offset_rad));
        freqs.push_back(s.frequency_offset_hz);
    }
    line("sweep: %zu steps, %zu distinct phase offsets, %zu distinct frequency offsets",
         c.steps.size(), distinct(phases, 1e-9), distinct(freqs, 1e-6));
    const auto& r = c.residuals;
    line("residuals: RMS %.4g e- over %zu readings of %zu pixels; normalised RMS %.4g "
         "(1: explained to the noise%s)",
         r.rms_e, r.readings, r.pixels, r.normalised_rms,
         std::isnan(r.normalised_rms) ? "; NaN: no noise model" : "");
    double mlo = 0, mhi = 0, mrms = 0;
    (void)range_of(r.rms_map.pixels, mlo, mhi, mrms);
    line("residual RMS per pixel: %.4g .. %.4g e-", mlo, mhi);
    if (!c.steps.empty()) {
        // RMS over the steps that measured it; "not measured" where none did.
        auto over_steps = [&](double calibration_step::*m, const char* unit) {
            double sum2 = 0;
            std::size_t n = 0;
            for (const auto& s : c.steps)
                if (std::isfinite(s.*m)) {
                    sum2 += s.*m * s.*m;
                    ++n;
                }
            return n ? detail::text_lines::format("%.4g %s", std::sqrt(sum2 / double(n)), unit)
                     : std::string("not measured");
        };
        line("error on the target, RMS over the steps: depth %s calibrated, %s uncalibrated; "
             "velocity %s calibrated, %s uncalibrated",
             over_steps(&calibration_step::depth_rms_m, "m").c_str(),
             over_steps(&calibration_step::uncalibrated_depth_rms_m, "m").c_str(),
             over_steps(&calibration_step::velocity_rms_mps, "m/s").c_str(),
             over_steps(&calibration_step::uncalibrated_velocity_rms_mps, "m/s").c_str());
    }
    if (per_step && !c.steps.empty()) {
        line("  %-4s %-14s %-16s %-26s %s", "step", "phase [rad]", "frequency [Hz]",
             "depth RMS [m] cal / uncal", "velocity RMS [m/s] cal / uncal");
        for (std::size_t i = 0; i < c.steps.size(); ++i) {
            const auto& s = c.steps[i];
            line("  %-4zu %-14.6f %-16.6g %-12.4g %-13.4g %-12.4g %.4g", i, s.phase_offset_rad,
                 s.frequency_offset_hz, s.depth_rms_m, s.uncalibrated_depth_rms_m,
                 s.velocity_rms_mps, s.uncalibrated_velocity_rms_mps);
        }
    }
    return out;
}

} // namespace dtof::io
