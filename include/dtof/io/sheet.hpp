#pragma once
// The overview sheet of a result folder (sheet.png): velocity (raw and
// denoised side by side when denoised, in one range, as the paper's Fig. 9),
// depth, amplitude and velocity sigma as colour maps, each with its colour bar, and
// the reason map with a legend giving each reason's colour and pixel count,
// on one page with a few lines of notes. The maps use the ranges of the
// single-map PNGs, so the sheet and velocity.png agree.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "../core/reason.hpp"
#include "colormap.hpp"
#include "error.hpp"
#include "png.hpp"

namespace dtof::io {

/// The colour of each pixel_reason on the sheet (Okabe-Ito's colour-blind
/// safe set; no_data in the maps' NaN grey).
inline constexpr std::array<rgb8, pixel_reason_count> reason_colours{{
    {0, 158, 115},   // ok
    nan_colour,      // no_data
    {230, 159, 0},   // saturated
    {86, 180, 233},  // low_signal
    {204, 121, 167}, // ambiguous
    {213, 94, 0},    // not_converged
    {0, 114, 178},   // out_of_range
}};

/// One colour-mapped panel of the sheet.
struct sheet_map {
    std::span<const float> data; ///< row-major, the sheet's width x height
    map_style style;
};

struct sheet_parts {
    int width = 0, height = 0;
    std::vector<sheet_map> maps;           ///< drawn in order, three to a row
    std::span<const std::uint8_t> reasons; ///< pixel_reason codes; empty: no reason panel
    std::vector<std::string> notes;        ///< lines printed under the title
    std::string title;
};

namespace detail {

/// The reason map at `scale`, with its label above and a legend to the right.
inline rendered_map render_reasons(std::span<const std::uint8_t> codes, int width, int height,
                                   int scale, int text_scale) {
    std::array<std::size_t, pixel_reason_count> counts{};
    for (std::uint8_t c : codes) {
        if (c >= pixel_reason_count)
            throw io_error("sheet: reason code " + std::to_string(c) + " is not a pixel_reason");
        ++counts[c];
    }
    const int ts = text_scale, margin = 8 * ts, label_h = line_height * ts;
    const int image_w = width * scale, image_h = height * scale;
    std::vector<std::string> lines;
    for (int k = 0; k < pixel_reason_count; ++k) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s %zu (%.1f %%)",
                      std::string(to_string(static_cast<pixel_reason>(k))).c_str(), counts[k],
                      codes.empty() ? 0.0 : 100.0 * counts[k] / codes.size());
        lines.emplace_back(buf);
    }
    const int swatch = 10 * ts, row_h = swatch + 4 * ts;
    int legend_w = 0;
    for (const auto& l : lines)
        legend_w = std::max(legend_w, swatch + 3 * ts + text_width(l) * ts);
    const int legend_x = margin + image_w + 2 * margin;
    rendered_map out;
    out.layout.scale = scale;
    out.layout.text_scale = ts;
    out.layout.image_x = margin;
    out.layout.image_y = margin + label_h;
    out.layout.image_w = image_w;
    out.layout.image_h = image_h;
    out.image = rgb_image(
        legend_x + legend_w + margin,
        std::max(margin + label_h + image_h, margin + label_h + pixel_reason_count * row_h) +
            margin,
        background);
    rgb_image& img = out.image;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            img.fill(margin + x * scale, margin + label_h + y * scale, scale, scale,
                     reason_colours[codes[static_cast<std::size_t>(y) * width + x]]);
    draw_text(img, margin, margin - 2 * ts, "reason (why a pixel has no value)", ink, ts);
    for (int k = 0; k < pixel_reason_count; ++k) {
        const int y = margin + label_h + k * row_h;
        img.fill(legend_x, y, swatch, swatch, reason_colours[static_cast<std::size_t>(k)]);
        draw_text(img, legend_x + swatch + 3 * ts, y + ts, lines[static_cast<std::size_t>(k)], ink,
                  ts);
    }
    return out;
}

inline void blit(rgb_image& dst, const rgb_image& src, int x0, int y0) {
    for (int y = 0; y < src.height; ++y)
        std::copy_n(src.pixels.data() + static_cast<std::size_t>(y) * src.width * 3,
                    static_cast<std::size_t>(src.width) * 3,
                    dst.pixels.data() + (static_cast<std::size_t>(y0 + y) * dst.width + x0) * 3);
}

} // namespace detail

/// The panels' upscaling: about 240 px tall, never below 1.
inline int sheet_scale(int width, int height) {
    const int by_height = std::max(1, 240 / std::max(height, 1));
    const int by_width = std::max(1, 720 / std::max(width, 1));
    return std::clamp(std::min(by_height, by_width), 1, 4);
}

/// A panel of the sheet: its top-left corner in the sheet, and where its
/// image and colour bar sit inside it (the reason panel has no bar).
struct sheet_panel {
    int x = 0, y = 0;
    map_layout layout;
};

struct rendered_sheet {
    rgb_image image;
    std::vector<sheet_panel> panels; ///< the maps in order, then the reasons
};

/// The sheet: the title and notes on top, then the panels, three to a row
/// (each panel's own style.scale is replaced by sheet_scale).
inline rendered_sheet render_sheet(const sheet_parts& parts) {
    if (parts.width <= 0 || parts.height <= 0)
        throw io_error("sheet: size " + std::to_string(parts.width) + " x " +
                       std::to_string(parts.height) + " must be positive");
    const std::size_t n =
        static_cast<std::size_t>(parts.width) * static_cast<std::size_t>(parts.height);
    if (!parts.reasons.empty() && parts.reasons.size() != n)
        throw io_error("sheet: " + std::to_string(parts.reasons.size()) + " reason codes for " +
                       std::to_string(n) + " pixels");
    const int scale = sheet_scale(parts.width, parts.height);
    std::vector<rendered_map> drawn;
    int text_scale = 1;
    for (const auto& m : parts.maps) {
        map_style style = m.style;
        style.scale = scale;
        drawn.push_back(render_map(m.data, parts.width, parts.height, style));
        text_scale = drawn.back().layout.text_scale;
    }
    if (!parts.reasons.empty())
        drawn.push_back(
            detail::render_reasons(parts.reasons, parts.width, parts.height, scale, text_scale));
    const int ts = text_scale, margin = 8 * ts, line = detail::line_height * ts;
    constexpr int per_row = 3;
    const int rows = static_cast<int>((drawn.size() + per_row - 1) / per_row);
    std::vector<int> col_w(per_row, 0), row_h(static_cast<std::size_t>(rows), 0);
    for (std::size_t i = 0; i < drawn.size(); ++i) {
        col_w[i % per_row] = std::max(col_w[i % per_row], drawn[i].image.width);
        row_h[i / per_row] = std::max(row_h[i / per_row], drawn[i].image.height);
    }
    const int head_h = margin + line * static_cast<int>(1 + parts.notes.size()) + margin / 2;
    int width = 0, height = head_h;
    for (int w : col_w)
        width += w;
    for (int h : row_h)
        height += h;
    width = std::max(width, margin + detail::text_width(parts.title) * ts + margin);
    for (const auto& l : parts.notes)
        width = std::max(width, margin + detail::text_width(l) * ts + margin);
    rendered_sheet out{rgb_image(width, height, detail::background), {}};
    rgb_image& sheet = out.image;
    detail::draw_text(sheet, margin, margin, parts.title, detail::ink, ts);
    for (std::size_t i = 0; i < parts.notes.size(); ++i)
        detail::draw_text(sheet, margin, margin + line * static_cast<int>(1 + i), parts.notes[i],
                          detail::ink, ts);
    int y = head_h;
    for (int r = 0; r < rows; ++r) {
        int x = 0;
        for (int c = 0; c < per_row; ++c) {
            const std::size_t i = static_cast<std::size_t>(r * per_row + c);
            if (i < drawn.size()) {
                detail::blit(sheet, drawn[i].image, x, y);
                out.panels.push_back({x, y, drawn[i].layout});
            }
            x += col_w[static_cast<std::size_t>(c)];
        }
        y += row_h[static_cast<std::size_t>(r)];
    }
    return out;
}

} // namespace dtof::io
