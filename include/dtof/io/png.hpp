#pragma once
// Colour-mapped PNG images with a colour bar, tick labels and the quantity's
// unit, for velocity, depth and amplitude maps.
//
// The PNG files are framed here around zlib's deflate at its fastest level
// (detail::png_zlib): a map is written at sensor rate, and stb_image_write's
// encoder (a compressor search and a per-row filter choice, some 35-45 ms on a
// 640 x 480 map) costs far more than the bytes it saves. Nothing here has
// external linkage beyond inline functions, so a program may also use
// stb_image_write itself.
// Text is drawn with stb_easy_font (static functions, its own include guard).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <zlib.h>

#include "colormap.hpp"
#include "error.hpp"
#include "file.hpp"

#include <stb_easy_font.h>

namespace dtof::io {

/// An 8-bit RGB image, rows top to bottom.
struct rgb_image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> pixels; ///< 3 bytes per pixel, row-major

    rgb_image() = default;
    rgb_image(int w, int h, rgb8 fill) : width(w), height(h), pixels(std::size_t(w) * h * 3) {
        if (fill == rgb8{}) return;
        if (fill.r == fill.g && fill.g == fill.b) {
            std::memset(pixels.data(), fill.r, pixels.size());
            return;
        }
        for (std::size_t i = 0; i < pixels.size(); i += 3) {
            pixels[i] = fill.r;
            pixels[i + 1] = fill.g;
            pixels[i + 2] = fill.b;
        }
    }
    rgb8 at(int x, int y) const {
        const std::size_t i = (std::size_t(y) * width + x) * 3;
        return {pixels[i], pixels[i + 1], pixels[i + 2]};
    }
    void set(int x, int y, rgb8 c) {
        if (x < 0 || y < 0 || x >= width || y >= height) return;
        const std::size_t i = (std::size_t(y) * width + x) * 3;
        pixels[i] = c.r;
        pixels[i + 1] = c.g;
        pixels[i + 2] = c.b;
    }
    /// Fills [x, x + w) x [y, y + h), clipped to the image.
    void fill(int x, int y, int w, int h, rgb8 c) {
        for (int yy = std::max(y, 0); yy < std::min(y + h, height); ++yy)
            for (int xx = std::max(x, 0); xx < std::min(x + w, width); ++xx)
                set(xx, yy, c);
    }
};

namespace detail {

inline constexpr rgb8 background{255, 255, 255};
inline constexpr rgb8 ink{20, 20, 20};
/// stb_easy_font's line height [pixels at text scale 1].
inline constexpr int line_height = 12;

inline int text_width(std::string_view text) {
    std::string s(text);
    return stb_easy_font_width(s.data());
}

/// Draws `text` with its top-left corner at (x, y), each font pixel a
/// `scale` x `scale` block.
inline void draw_text(rgb_image& img, int x, int y, std::string_view text, rgb8 colour, int scale) {
    std::string s(text);
    std::vector<char> buffer(s.size() * 600 + 64);
    unsigned char c4[4] = {colour.r, colour.g, colour.b, 255};
    const int quads = stb_easy_font_print(0.0f, 0.0f, s.data(), c4, buffer.data(),
                                          static_cast<int>(buffer.size()));
    // Each vertex: float x, y, z and 4 colour bytes; four vertices per quad.
    struct vertex {
        float x, y, z;
        unsigned char c[4];
    };
    static_assert(sizeof(vertex) == 16);
    for (int q = 0; q < quads; ++q) {
        vertex v[4];
        std::memcpy(v, buffer.data() + static_cast<std::size_t>(q) * sizeof v, sizeof v);
        float x0 = v[0].x, x1 = v[0].x, y0 = v[0].y, y1 = v[0].y;
        for (const auto& p : v) {
            x0 = std::min(x0, p.x);
            x1 = std::max(x1, p.x);
            y0 = std::min(y0, p.y);
            y1 = std::max(y1, p.y);
        }
        const int ix0 = static_cast<int>(std::lround(x0 * scale)),
                  ix1 = static_cast<int>(std::lround(x1 * scale));
        const int iy0 = static_cast<int>(std::lround(y0 * scale)),
                  iy1 = static_cast<int>(std::lround(y1 * scale));
        img.fill(x + ix0, y + iy0, ix1 - ix0, iy1 - iy0, colour);
    }
}

/// Evenly spaced "nice" ticks (steps of 1, 2, 2.5 or 5 times a power of ten) within [lo, hi].
struct tick {
    double value;
    std::string text;
};

inline std::vector<tick> nice_ticks(double lo, double hi, int target = 5) {
    std::vector<tick> out;
    const double span = hi - lo;
    if (!(span > 0) || !std::isfinite(span)) return out;
    const double raw = span / std::max(1, target - 1);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double norm = raw / mag;
    const double nice = norm < 1.5    ? 1.0
                        : norm < 2.25 ? 2.0
                        : norm < 3.5  ? 2.5
                        : norm < 7.5  ? 5.0
                                      : 10.0;
    const double step = nice * mag;
    int decimals = 0;
    while (decimals < 12) {
        const double scaled = step * std::pow(10.0, decimals);
        if (std::fabs(scaled - std::round(scaled)) < 1e-6 * scaled) break;
        ++decimals;
    }
    const double first = std::ceil(lo / step - 1e-9);
    for (double i = first;; i += 1.0) {
        double t = i * step;
        if (t > hi + 1e-9 * step) break;
        if (std::fabs(t) < 1e-9 * step) t = 0.0; // no "-0.00"
        char buf[64];
        // Beyond 1e5 or below 1e-3 the fixed-point labels grow long: %g.
        if (mag >= 1e5 || mag < 1e-3)
            std::snprintf(buf, sizeof buf, "%g", t);
        else
            std::snprintf(buf, sizeof buf, "%.*f", decimals, t);
        out.push_back({t, buf});
        if (out.size() > 50) break;
    }
    return out;
}

/// The PNG framing around zlib's deflate.
namespace png_zlib {

inline void put_be32(unsigned char* p, std::uint32_t v) {
    p[0] = static_cast<unsigned char>(v >> 24);
    p[1] = static_cast<unsigned char>(v >> 16);
    p[2] = static_cast<unsigned char>(v >> 8);
    p[3] = static_cast<unsigned char>(v);
}

/// The CRC-32 of a chunk's type and data, as PNG stores it (zlib's crc32).
inline std::uint32_t chunk_crc(const unsigned char* p, std::size_t n) {
    return static_cast<std::uint32_t>(::crc32(0L, p, static_cast<uInt>(n)));
}

/// The PNG file of an 8-bit RGB image: one IDAT chunk, zlib at its fastest
/// level, every row with filter None. A colour-mapped image repeats colours
/// (along a row, from the row above, the background), which LZ77 finds as
/// they are; Sub or Up residuals break those repeats up (on the result maps
/// they make the files 10-60 % larger and deflate no faster).
/// The rows reach deflate through a small buffer that adds their filter
/// bytes, not a copy of the whole image, and the file grows as deflate
/// writes it: freshly touched memory costs page faults as well as the copy,
/// and a buffer of the worst case would be some three times the file.
inline std::string encode_rgb8(const unsigned char* px, int width, int height) {
    const std::size_t stride = static_cast<std::size_t>(width) * 3;
    const std::size_t rows = static_cast<std::size_t>(height);
    z_stream z{};
    if (deflateInit2(&z, Z_BEST_SPEED, Z_DEFLATED, 15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        throw io_error("png: zlib could not start a deflate stream");
    struct ender {
        z_stream* z;
        ~ender() { deflateEnd(z); }
    } end_stream{&z};
    const std::size_t scanline_bytes = (stride + 1) * rows;
    static constexpr unsigned char signature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    // signature, IHDR (12 + 13), IDAT (12 + zlib stream), IEND (12)
    std::string file;
    file.reserve(8 + 25 + 12 + scanline_bytes / 3 + 12); // grows if need be
    unsigned char head[8 + 25 + 8];
    unsigned char* o = head;
    std::memcpy(o, signature, 8);
    o += 8;
    put_be32(o, 13);
    std::memcpy(o + 4, "IHDR", 4);
    put_be32(o + 8, static_cast<std::uint32_t>(width));
    put_be32(o + 12, static_cast<std::uint32_t>(height));
    o[16] = 8; // bit depth
    o[17] = 2; // colour type: RGB
    o[18] = 0; // deflate
    o[19] = 0; // adaptive filtering
    o[20] = 0; // no interlace
    put_be32(o + 21, chunk_crc(o + 4, 17));
    o += 25;
    std::memcpy(o + 4, "IDAT", 4); // the length once known
    file.append(reinterpret_cast<const char*>(head), sizeof head);
    // Whole rows, some 64 KiB at a time (at least one row), in and out.
    const std::size_t per_block = std::max<std::size_t>(1, (std::size_t{64} << 10) / (stride + 1));
    std::vector<unsigned char> block(std::min(per_block, rows) * (stride + 1));
    unsigned char out[std::size_t{64} << 10];
    for (std::size_t r = 0; r < rows; r += per_block) {
        const std::size_t n = std::min(per_block, rows - r);
        for (std::size_t k = 0; k < n; ++k) {
            block[k * (stride + 1)] = 0; // filter None
            std::memcpy(&block[k * (stride + 1) + 1], px + (r + k) * stride, stride);
        }
        z.next_in = block.data();
        z.avail_in = static_cast<uInt>(n * (stride + 1));
        const bool last = r + n == rows;
        for (;;) {
            z.next_out = out;
            z.avail_out = sizeof out;
            const int rc = deflate(&z, last ? Z_FINISH : Z_NO_FLUSH);
            if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR)
                throw io_error("png: zlib could not compress the image");
            file.append(reinterpret_cast<const char*>(out), sizeof out - z.avail_out);
            if (rc == Z_STREAM_END) break;
            if (!last && z.avail_in == 0 && z.avail_out != 0) break;
        }
    }
    const std::size_t zlen = z.total_out;
    unsigned char* const idat = reinterpret_cast<unsigned char*>(file.data()) + 8 + 25;
    put_be32(idat, static_cast<std::uint32_t>(zlen));
    unsigned char tail[4 + 12];
    put_be32(tail, static_cast<std::uint32_t>(
                       crc32(crc32(0L, idat + 4, 4), idat + 8, static_cast<uInt>(zlen))));
    put_be32(tail + 4, 0);
    std::memcpy(tail + 8, "IEND", 4);
    put_be32(tail + 12, chunk_crc(tail + 8, 4));
    file.append(reinterpret_cast<const char*>(tail), sizeof tail);
    return file;
}

} // namespace png_zlib

} // namespace detail

/// What a colour-mapped image shows and how it is drawn.
struct map_style {
    colormap map = colormap::viridis;
    display_range range{};
    std::string label; ///< quantity and unit, e.g. "velocity [m/s]"
    int scale = 0;     ///< integer upscaling of each pixel; 0 picks one (about 360 px tall)
};

/// Where the parts of a rendered map sit in the canvas [pixels].
struct map_layout {
    int scale = 1;      ///< pixel upscaling
    int text_scale = 1; ///< font pixel size
    int image_x = 0, image_y = 0, image_w = 0, image_h = 0;
    int bar_x = 0, bar_y = 0, bar_w = 0, bar_h = 0;
};

struct rendered_map {
    rgb_image image;
    map_layout layout;
};

/// The automatic upscaling: small sensors (160 x 120) become about 360 px tall.
inline int auto_scale(int width, int height) {
    const int by_height = (360 + std::max(height, 1) - 1) / std::max(height, 1);
    const int by_width = std::max(1, 2048 / std::max(width, 1));
    return std::clamp(std::min(by_height, by_width), 1, 8);
}

/// Renders `data` (row-major, width x height) through a colour map with a colour
/// bar (ticks, labels, the unit) on the right and a grey "invalid" swatch when
/// some pixel is NaN.
inline rendered_map render_map(std::span<const float> data, int width, int height,
                               const map_style& style) {
    if (width <= 0 || height <= 0)
        throw io_error("colour map: image size " + std::to_string(width) + " x " +
                       std::to_string(height) + " must be positive");
    if (data.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
        throw io_error("colour map: " + std::to_string(data.size()) + " values for a " +
                       std::to_string(width) + " x " + std::to_string(height) + " image");
    if (!std::isfinite(style.range.lo) || !std::isfinite(style.range.hi) ||
        style.range.hi < style.range.lo)
        throw io_error("colour map: display range [" + std::to_string(style.range.lo) + ", " +
                       std::to_string(style.range.hi) + "] must be finite with lo <= hi");
    display_range range = style.range;
    if (!(range.hi > range.lo)) {
        range.lo -= 0.5;
        range.hi += 0.5;
    }
    map_layout L;
    L.scale = style.scale > 0 ? style.scale : auto_scale(width, height);
    if (static_cast<double>(width) * L.scale * static_cast<double>(height) * L.scale > 1e8)
        throw io_error("colour map: scale " + std::to_string(L.scale) +
                       " makes the image too large");
    L.image_w = width * L.scale;
    L.image_h = height * L.scale;
    L.text_scale = L.image_h >= 300 ? 2 : 1;
    const int ts = L.text_scale;
    const int margin = 8 * ts;
    const int label_h = detail::line_height * ts;
    L.image_x = margin;
    L.image_y = margin + label_h;
    L.bar_x = L.image_x + L.image_w + 2 * margin;
    L.bar_y = L.image_y;
    L.bar_w = 12 * ts;
    L.bar_h = std::max(L.image_h, 100 * ts);

    const auto ticks = detail::nice_ticks(range.lo, range.hi);
    int tick_text_w = 0;
    for (const auto& t : ticks)
        tick_text_w = std::max(tick_text_w, detail::text_width(t.text) * ts);
    const int tick_len = 4 * ts;
    const int text_x = L.bar_x + L.bar_w + tick_len + 2 * ts;
    bool any_nan = false;
    for (float v : data)
        any_nan = any_nan || std::isnan(v);
    const int swatch = 10 * ts;
    const int legend_h = any_nan ? swatch + margin : 0;
    const int legend_w = any_nan ? swatch + 3 * ts + detail::text_width("invalid") * ts : 0;

    const int canvas_w = std::max({text_x + tick_text_w + margin,
                                   L.image_x + detail::text_width(style.label) * ts + margin,
                                   L.bar_x + legend_w + margin});
    const int canvas_h = std::max(L.image_y + L.image_h, L.bar_y + L.bar_h + legend_h) + margin;
    rendered_map out{rgb_image(canvas_w, canvas_h, detail::background), L};
    rgb_image& img = out.image;

    // The image lies inside the canvas: each data row becomes one canvas row
    // (its values repeated L.scale times), copied to the L.scale - 1 rows below.
    const std::size_t canvas_stride = static_cast<std::size_t>(canvas_w) * 3;
    for (int y = 0; y < height; ++y) {
        std::uint8_t* row = img.pixels.data() +
                            static_cast<std::size_t>(L.image_y + y * L.scale) * canvas_stride +
                            static_cast<std::size_t>(L.image_x) * 3;
        detail::colour_row(style.map, data.data() + std::size_t(y) * width,
                           static_cast<std::size_t>(width), range.lo, range.hi, L.scale, row);
        for (int k = 1; k < L.scale; ++k)
            std::memcpy(row + static_cast<std::size_t>(k) * canvas_stride, row,
                        static_cast<std::size_t>(L.image_w) * 3);
    }

    // The bar: top is hi, bottom is lo, with a thin frame.
    for (int r = 0; r < L.bar_h; ++r) {
        const double t = L.bar_h > 1 ? 1.0 - static_cast<double>(r) / (L.bar_h - 1) : 0.5;
        img.fill(L.bar_x, L.bar_y + r, L.bar_w, 1, colour_at(style.map, t));
    }
    const rgb8 frame{90, 90, 90};
    img.fill(L.bar_x - 1, L.bar_y - 1, L.bar_w + 2, 1, frame);
    img.fill(L.bar_x - 1, L.bar_y + L.bar_h, L.bar_w + 2, 1, frame);
    img.fill(L.bar_x - 1, L.bar_y - 1, 1, L.bar_h + 2, frame);
    img.fill(L.bar_x + L.bar_w, L.bar_y - 1, 1, L.bar_h + 2, frame);
    for (const auto& t : ticks) {
        const double f = (t.value - range.lo) / (range.hi - range.lo);
        const int y = L.bar_y + L.bar_h - 1 - static_cast<int>(std::lround(f * (L.bar_h - 1)));
        img.fill(L.bar_x + L.bar_w, y, tick_len, std::max(1, ts / 2 + 1), detail::ink);
        detail::draw_text(img, text_x, y - 4 * ts, t.text, detail::ink, ts);
    }
    detail::draw_text(img, L.image_x, margin - 2 * ts, style.label, detail::ink, ts);
    if (any_nan) {
        const int y = L.bar_y + L.bar_h + margin;
        img.fill(L.bar_x, y, swatch, swatch, nan_colour);
        detail::draw_text(img, L.bar_x + swatch + 3 * ts, y + 1 * ts, "invalid", detail::ink, ts);
    }
    return out;
}

/// The PNG file of an image, in memory.
inline std::string encode_png(const rgb_image& img) {
    if (img.width <= 0 || img.height <= 0 ||
        img.pixels.size() != std::size_t(img.width) * std::size_t(img.height) * 3 ||
        static_cast<double>(img.width) * 3 * img.height > 1.5e9)
        throw io_error("PNG encoding failed for a " + std::to_string(img.width) + " x " +
                       std::to_string(img.height) + " image");
    return detail::png_zlib::encode_rgb8(img.pixels.data(), img.width, img.height);
}

/// Writes an image as a PNG file (replaced atomically).
inline void write_png(const std::filesystem::path& path, const rgb_image& img) {
    const std::string bytes = encode_png(img);
    write_file_atomically(path, {bytes});
}

/// Renders and writes a colour-mapped PNG of `data` (row-major, w x h):
/// `label_with_unit` such as "velocity [m/s]" heads the image; `scale` 0 picks
/// an upscaling.
inline void write_colormapped_png(const std::filesystem::path& path, std::span<const float> data,
                                  int w, int h, colormap map, double lo, double hi,
                                  std::string_view label_with_unit, int scale = 0) {
    rendered_map r;
    try {
        r = render_map(data, w, h, {map, {lo, hi}, std::string(label_with_unit), scale});
    } catch (const io_error& e) {
        throw io_error(path.string() + ": " + e.what());
    }
    write_png(path, r.image);
}

inline void write_colormapped_png(const std::filesystem::path& path, const float* data, int w,
                                  int h, colormap map, double lo, double hi,
                                  std::string_view label_with_unit, int scale = 0) {
    const std::size_t n = w > 0 && h > 0 ? std::size_t(w) * std::size_t(h) : 0;
    write_colormapped_png(path, std::span<const float>(data, n), w, h, map, lo, hi, label_with_unit,
                          scale);
}

} // namespace dtof::io
