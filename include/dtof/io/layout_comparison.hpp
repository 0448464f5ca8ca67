#pragma once
// A comparison of sensor layouts (dtof/sim/layout_comparison.hpp) as a folder
// (docs/layouts.md, "Comparing designs"): comparison.json (everything
// measured, per layout, with the pixel sets and units), comparison.csv (one
// row per layout, the same numbers flat) and sheet.png (the velocity and
// depth maps and their errors of every layout side by side, one colour scale
// per row). Written whole or not at all. Needs dtof::io and the pipeline.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "../sim/layout_comparison.hpp"
#include "atomic_folder.hpp"
#include "colormap.hpp"
#include "file.hpp"
#include "png.hpp"

namespace dtof::io {

/// A comparison folder replaces an earlier one (it holds comparison.json) or
/// an empty folder, never another folder.
inline replace_policy comparison_folder_policy() {
    return {true, "comparison.json", "comparison"};
}

/// One flat column of comparison.csv: name (with its unit) and value.
using comparison_column = std::pair<std::string, double>;

/// The numbers of one layout, flat, in a fixed order (comparison.csv's
/// columns; NaN where not measured).
inline std::vector<comparison_column> comparison_columns(const sim::layout_report& l) {
    std::vector<comparison_column> c;
    auto add = [&](std::string n, double v) { c.emplace_back(std::move(n), v); };
    add("capture_time_s", l.capture_time_s);
    add("slots", static_cast<double>(l.slot_starts_s.size()));
    add("pixels", static_cast<double>(l.pixels));
    add("valid_fraction", l.valid_fraction);
    for (int k = 1; k < pixel_reason_count; ++k)
        add("invalid_" + std::string(to_string(static_cast<pixel_reason>(k))),
            static_cast<double>(l.reasons[static_cast<std::size_t>(k)]));
    add("velocity_range_mps", l.velocity_range_mps);
    add("depth_range_m", l.depth_range_m);
    const std::pair<const char*, const sim::quantity_report*> qs[] = {{"velocity", &l.velocity},
                                                                      {"depth", &l.depth}};
    for (const auto& [name, q] : qs) {
        const std::string unit = std::string(name) == "velocity" ? "_mps" : "_m";
        const std::pair<const char*, const sim::set_errors*> sets[] = {
            {"interior", &q->interior},
            {"steady", &q->steady},
            {"swept", &q->swept},
            {"swept_any", &q->swept_any}};
        for (const auto& [set, e] : sets) {
            const std::string p = std::string(name) + "_" + set + "_";
            add(p + "pixels", static_cast<double>(e->pixels));
            add(p + "valid", static_cast<double>(e->valid));
            add(p + "rmse" + unit, e->rmse);
            add(p + "median_abs" + unit, e->median_abs);
            add(p + "median_sigma" + unit, e->median_sigma);
            add(p + "z_std", e->z_std);
            if (std::string(set) == "interior") add(p + "median_crlb" + unit, e->median_crlb);
        }
        add(std::string(name) + "_wrap_fraction", q->wrap_fraction);
        add(std::string(name) + "_esf_10_90_px", q->esf.width_px);
    }
    return c;
}

inline nlohmann::json describe(const sim::set_errors& e, const char* unit) {
    return {{"pixels", e.pixels},
            {"valid", e.valid},
            {"unit", unit},
            {"rmse", e.rmse},
            {"median_abs", e.median_abs},
            {"median_sigma", e.median_sigma},
            {"z_std", e.z_std},
            {"median_crlb", e.median_crlb}};
}

inline nlohmann::json describe(const sim::edge_spread& e) {
    nlohmann::json j = {{"measured", e.measured},
                        {"width_10_90_px", e.width_px},
                        {"low", e.low},
                        {"high", e.high},
                        {"noise", e.noise},
                        {"samples", e.samples},
                        {"distance_px", e.distance_px},
                        {"mean", e.value},
                        {"monotone", e.monotone}};
    if (!e.measured) j["why_not"] = e.why_not;
    return j;
}

inline nlohmann::json describe(const sim::quantity_report& q, const char* unit) {
    return {{"interior", describe(q.interior, unit)},
            {"steady", describe(q.steady, unit)},
            {"swept", describe(q.swept, unit)},
            {"swept_any", describe(q.swept_any, unit)},
            {"wraps", q.wraps},
            {"wrap_fraction", q.wrap_fraction},
            {"edge_spread", describe(q.esf)}};
}

/// What the sheet shows: per row the quantity, its unit and the colour scale
/// shared by every layout in that row.
struct sheet_row {
    std::string quantity, unit;
    colormap map = colormap::viridis;
    display_range range{};
};

namespace detail {

inline image_buffer<float> error_map(const image_buffer<float>& est,
                                     const image_buffer<float>& truth) {
    image_buffer<float> e(est.width, est.height, std::nanf(""));
    for (std::size_t i = 0; i < e.pixels.size(); ++i)
        e.pixels[i] = est.pixels[i] - truth.pixels[i]; // NaN where either is
    return e;
}

/// The maps of row `row` (0 velocity, 1 depth, 2 velocity error, 3 depth
/// error) of a layout; errors against the reference-time truth.
inline image_buffer<float> sheet_map(const sim::layout_report& l, int row) {
    switch (row) {
    case 0:
        return l.rec.velocity_mps;
    case 1:
        return l.rec.depth_m;
    case 2:
        return error_map(l.rec.velocity_mps, l.truth_reference.velocity_mps);
    default:
        return error_map(l.rec.depth_m, l.truth_reference.depth_m);
    }
}

} // namespace detail

/// The sheet's rows and colour scales: the 1 % tails of the finite values of
/// all layouts in a row clipped (velocity and the errors symmetric about 0,
/// depth between its percentiles).
inline std::vector<sheet_row> sheet_rows(const sim::layout_comparison& c) {
    std::vector<sheet_row> rows{{"velocity", "m/s", colormap::diverging_blue_red, {}},
                                {"depth", "m", colormap::viridis, {}},
                                {"velocity error", "m/s", colormap::diverging_blue_red, {}},
                                {"depth error", "m", colormap::diverging_blue_red, {}}};
    for (int r = 0; r < 4; ++r) {
        std::vector<float> all;
        for (const auto& l : c.layouts) {
            const auto m = detail::sheet_map(l, r);
            all.insert(all.end(), m.pixels.begin(), m.pixels.end());
        }
        rows[static_cast<std::size_t>(r)].range =
            auto_range(all, r == 1 ? range_kind::percentile : range_kind::symmetric, 1.0);
    }
    return rows;
}

/// The sheet: one column per layout, the rows of sheet_rows, each cell with
/// its colour bar (the same scale across a row), a title line above.
inline rgb_image comparison_sheet(const sim::layout_comparison& c) {
    if (c.layouts.empty()) throw io_error("comparison sheet: no layouts");
    const auto rows = sheet_rows(c);
    std::vector<std::vector<rendered_map>> cells(rows.size());
    int width = 0, height = 0;
    std::vector<int> col_w(c.layouts.size(), 0), row_h(rows.size(), 0);
    for (std::size_t r = 0; r < rows.size(); ++r)
        for (std::size_t k = 0; k < c.layouts.size(); ++k) {
            const auto m = detail::sheet_map(c.layouts[k], static_cast<int>(r));
            map_style style{
                rows[r].map, rows[r].range,
                c.layouts[k].layout + ": " + rows[r].quantity + " [" + rows[r].unit + "]", 0};
            cells[r].push_back(render_map(m.pixels, m.width, m.height, style));
            col_w[k] = std::max(col_w[k], cells[r].back().image.width);
            row_h[r] = std::max(row_h[r], cells[r].back().image.height);
        }
    for (int w : col_w)
        width += w;
    for (int h : row_h)
        height += h;
    const int ts = 2;
    const std::string title = "scene " + c.scene +
                              ": each row has one colour scale (1 % tails "
                              "clipped); errors against the truth at the "
                              "reference time; grey: invalid";
    const int title_h = (::dtof::io::detail::line_height + 8) * ts;
    width = std::max(width, ::dtof::io::detail::text_width(title) * ts + 16);
    rgb_image sheet(width, height + title_h, ::dtof::io::detail::background);
    ::dtof::io::detail::draw_text(sheet, 8, 8, title, ::dtof::io::detail::ink, ts);
    int y = title_h;
    for (std::size_t r = 0; r < rows.size(); ++r) {
        int x = 0;
        for (std::size_t k = 0; k < c.layouts.size(); ++k) {
            const rgb_image& img = cells[r][k].image;
            for (int yy = 0; yy < img.height; ++yy)
                for (int xx = 0; xx < img.width; ++xx)
                    sheet.set(x + xx, y + yy, img.at(xx, yy));
            x += col_w[k];
        }
        y += row_h[r];
    }
    return sheet;
}

/// comparison.json: the settings in `settings` (what the caller asked for)
/// and, per layout, everything measured.
inline nlohmann::json describe(const sim::layout_comparison& c,
                               const nlohmann::json& settings = nlohmann::json::object()) {
    nlohmann::json j;
    j["format"] = "dtof-layout-comparison";
    j["version"] = 1;
    j["settings"] = settings;
    j["scene"] = c.scene;
    if (c.edge)
        j["edge"] = {{"x0_px", c.edge->x0},
                     {"slope", c.edge->slope},
                     {"angle_from_vertical_deg", c.edge->angle_rad() * 180.0 / pi},
                     {"rows", {c.edge->first_row, c.edge->last_row}},
                     {"found_in_rows", c.edge->rows},
                     {"what", "x = x0 + slope y [pixels], from the depth truth at the reference "
                              "time; the edge-spread functions are measured across it"}};
    j["pixel_sets"] = {
        {"all", "every pixel of the sensor-0 grid"},
        {"surface", "the pixel's rays meet one surface at the reference time"},
        {"steady", "they meet the same surface at the start of every exposure slot"},
        {"swept", "surface but not steady: an edge crosses the pixel between the first and the "
                  "last slot (errors against the reference-time truth)"},
        {"swept_any", "swept in any of the layouts compared: the same pixels for every layout"},
        {"interior", "steady, and no pixel that is not steady within the interior margin"},
        {"errors", "over the pixels of a set that the reconstruction marks ok"}};
    j["swept_any_pixels"] = c.swept_any_pixels;
    const auto rows = sheet_rows(c);
    nlohmann::json sheet = nlohmann::json::array();
    for (const auto& r : rows)
        sheet.push_back({{"quantity", r.quantity},
                         {"unit", r.unit},
                         {"colormap", r.map == colormap::viridis ? "viridis" : "blue_red"},
                         {"lo", r.range.lo},
                         {"hi", r.range.hi}});
    j["sheet"] = {{"file", "sheet.png"},
                  {"columns", nlohmann::json::array()},
                  {"rows", sheet},
                  {"scale", "per row, the same for every layout: the 1 % tails of the finite "
                            "values of all layouts clipped"}};
    nlohmann::json layouts = nlohmann::json::array();
    for (const auto& l : c.layouts) {
        j["sheet"]["columns"].push_back(l.layout);
        nlohmann::json reasons;
        for (int k = 0; k < pixel_reason_count; ++k)
            reasons[std::string(to_string(static_cast<pixel_reason>(k)))] =
                l.reasons[static_cast<std::size_t>(k)];
        nlohmann::json subframes = nlohmann::json::array();
        for (const auto& s : l.meta.subframes)
            subframes.push_back({{"start_s", s.start_s},
                                 {"plane", s.plane},
                                 {"sensor", s.sensor},
                                 {"pixels", s.pixels == pixel_set::all    ? "all"
                                            : s.pixels == pixel_set::even ? "even"
                                                                          : "odd"}});
        layouts.push_back(
            {{"layout", l.layout},
             {"estimator", l.estimator},
             {"subframes", subframes},
             {"slot_starts_s", l.slot_starts_s},
             {"capture_time_s", l.capture_time_s},
             {"pixels",
              {{"all", l.pixels},
               {"surface", l.surface_pixels},
               {"steady", l.steady_pixels},
               {"swept", l.swept_pixels},
               {"interior", l.interior_pixels}}},
             {"valid_fraction", l.valid_fraction},
             {"reasons", reasons},
             {"ambiguity",
              {{"velocity_range_mps", l.velocity_range_mps},
               {"depth_range_m", l.depth_range_m},
               {"velocity_wrap_fraction", l.velocity.wrap_fraction},
               {"depth_wrap_fraction", l.depth.wrap_fraction},
               {"over", "valid steady pixels whose |error| exceeds half the alias period"}}},
             {"velocity", describe(l.velocity, "m/s")},
             {"depth", describe(l.depth, "m")}});
    }
    j["layouts"] = layouts;
    return j;
}

/// comparison.csv: a header line and one line per layout (comparison_columns).
inline std::string comparison_csv(const sim::layout_comparison& c) {
    std::string out = "layout";
    if (c.layouts.empty()) return out + "\n";
    for (const auto& col : comparison_columns(c.layouts.front()))
        out += "," + col.first;
    out += "\n";
    char buf[64];
    for (const auto& l : c.layouts) {
        out += l.layout;
        for (const auto& col : comparison_columns(l)) {
            if (std::isnan(col.second))
                out += ",nan";
            else {
                std::snprintf(buf, sizeof buf, ",%.9g", col.second);
                out += buf;
            }
        }
        out += "\n";
    }
    return out;
}

/// Writes `dir` (comparison.json, comparison.csv, sheet.png) whole or not at
/// all; an existing comparison folder (one with comparison.json) or empty
/// folder is replaced, any other folder never. Throws io_error.
inline void write_layout_comparison(const std::filesystem::path& dir,
                                    const sim::layout_comparison& c,
                                    const nlohmann::json& settings = nlohmann::json::object()) {
    const std::string json = describe(c, settings).dump(2) + "\n";
    const std::string csv = comparison_csv(c);
    const std::string png = encode_png(comparison_sheet(c));
    write_folder_atomically(
        dir,
        [&](const std::filesystem::path& staging) {
            write_file(staging / "comparison.csv", {csv});
            write_file(staging / "sheet.png", {png});
            write_file(staging / "comparison.json", {json});
        },
        comparison_folder_policy());
}

} // namespace dtof::io
