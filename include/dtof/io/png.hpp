#pragma once
// Colour-mapped PNG images with a colour bar, tick labels and the quantity's
// unit, for velocity, depth and amplitude maps.
//
// The PNG encoder is this header's own (detail::png_zlib): a map is written
// at sensor rate, and a general-purpose compressor's search (stb_image_write
// spends some 50 ms on a 640 x 480 map) costs far more than the bytes it
// saves. The rows, unfiltered (see deflate_rows), are compressed by
// greedy LZ77 (one hash probe per position, matches of 4 to 258 bytes within
// 32 KiB) into one deflate block with the fixed Huffman codes: a valid PNG
// (8-bit RGB, one IDAT chunk) that any reader decodes, on result maps about
// a third smaller than stb_image_write's at its default level. Nothing here
// has external linkage beyond inline functions, so a program may also use
// stb_image_write itself.
// Text is drawn with stb_easy_font (static functions, its own include guard).
#include <algorithm>
#include <array>
#include <bit>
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
        std::snprintf(buf, sizeof buf, "%.*f", decimals, t);
        out.push_back({t, buf});
        if (out.size() > 50) break;
    }
    return out;
}

/// The PNG encoder: filtering, a fast deflate (greedy LZ77, fixed Huffman
/// codes), the zlib and PNG framing with their checksums.
namespace png_zlib {

/// CRC-32 (ISO 3309, as PNG chunks use), eight bytes a step.
struct crc_tables {
    std::uint32_t t[8][256];
};

constexpr crc_tables make_crc_tables() {
    crc_tables c{};
    for (std::uint32_t n = 0; n < 256; ++n) {
        std::uint32_t v = n;
        for (int k = 0; k < 8; ++k)
            v = (v & 1) ? 0xedb88320u ^ (v >> 1) : v >> 1;
        c.t[0][n] = v;
    }
    for (std::uint32_t n = 0; n < 256; ++n)
        for (int k = 1; k < 8; ++k)
            c.t[k][n] = (c.t[k - 1][n] >> 8) ^ c.t[0][c.t[k - 1][n] & 0xff];
    return c;
}

inline constexpr crc_tables crc = make_crc_tables();

inline std::uint32_t crc32(const unsigned char* p, std::size_t n) {
    std::uint32_t c = 0xffffffffu;
    for (; n >= 8; n -= 8, p += 8) {
        const std::uint32_t a = c ^ (std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 |
                                     std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24);
        c = crc.t[7][a & 0xff] ^ crc.t[6][(a >> 8) & 0xff] ^ crc.t[5][(a >> 16) & 0xff] ^
            crc.t[4][a >> 24] ^ crc.t[3][p[4]] ^ crc.t[2][p[5]] ^ crc.t[1][p[6]] ^ crc.t[0][p[7]];
    }
    for (; n > 0; --n, ++p)
        c = crc.t[0][(c ^ *p) & 0xff] ^ (c >> 8);
    return c ^ 0xffffffffu;
}

/// Adler-32 (RFC 1950): per block of at most 5552 bytes, s1 gains the sum of
/// the bytes and s2 the sum weighted by how many bytes remain, so that
/// neither needs the serial s2 += s1 chain (and neither overflows 32 bits).
struct adler32_state {
    static constexpr std::uint32_t mod = 65521;
    std::uint64_t s1 = 1, s2 = 0;

    void update(const unsigned char* p, std::size_t n) {
        while (n > 0) {
            const std::size_t len = std::min<std::size_t>(n, 5552);
            std::uint32_t sum = 0, weighted = 0;
            for (std::size_t k = 0; k < len; ++k) {
                sum += p[k];
                weighted += static_cast<std::uint32_t>(len - k) * p[k];
            }
            s2 = (s2 + len * s1 + weighted) % mod;
            s1 = (s1 + sum) % mod;
            p += len;
            n -= len;
        }
    }
    void zero_byte() { s2 = (s2 + s1) % mod; }
    std::uint32_t value() const { return static_cast<std::uint32_t>(s2 << 16 | s1); }
};

inline std::uint32_t adler32(const unsigned char* p, std::size_t n) {
    adler32_state a;
    a.update(p, n);
    return a.value();
}

/// Deflate's fixed Huffman code (RFC 1951, 3.2.6) for a literal/length
/// symbol, bit-reversed as the stream wants it, and its length.
struct code {
    std::uint32_t bits = 0;
    std::uint32_t length = 0;
};

constexpr std::uint32_t reverse_bits(std::uint32_t v, std::uint32_t n) {
    std::uint32_t r = 0;
    for (std::uint32_t i = 0; i < n; ++i)
        r |= ((v >> i) & 1u) << (n - 1 - i);
    return r;
}

constexpr code fixed_code(std::uint32_t sym) {
    if (sym < 144) return {reverse_bits(0x30 + sym, 8), 8};
    if (sym < 256) return {reverse_bits(0x190 + sym - 144, 9), 9};
    if (sym < 280) return {reverse_bits(sym - 256, 7), 7};
    return {reverse_bits(0xc0 + sym - 280, 8), 8};
}

/// Every literal (0..255) and match length (3..258) and distance (1..32768)
/// as the bits to write: the code, then its extra bits.
struct code_tables {
    code literal[256];
    code length[259];
    code distance_small[256]; ///< distances 1..256, by d - 1
    code distance_large[256]; ///< distances 257..32768, by (d - 1) >> 7
};

constexpr code_tables make_code_tables() {
    constexpr std::uint32_t len_base[29] = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                            15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                            67, 83, 99, 115, 131, 163, 195, 227, 258};
    constexpr std::uint32_t len_extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                             2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    constexpr std::uint32_t dist_base[30] = {
        1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
        193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
    constexpr std::uint32_t dist_extra[30] = {0, 0, 0, 0, 1, 1, 2, 2,  3,  3,  4,  4,  5,  5,  6,
                                              6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
    code_tables t{};
    for (std::uint32_t v = 0; v < 256; ++v)
        t.literal[v] = fixed_code(v);
    for (std::uint32_t len = 3; len <= 258; ++len) {
        std::uint32_t i = 28;
        while (len_base[i] > len)
            --i;
        const code c = fixed_code(257 + i);
        t.length[len] = {c.bits | (len - len_base[i]) << c.length, c.length + len_extra[i]};
    }
    auto distance = [&](std::uint32_t d) {
        std::uint32_t i = 29;
        while (dist_base[i] > d)
            --i;
        return code{reverse_bits(i, 5) | (d - dist_base[i]) << 5, 5 + dist_extra[i]};
    };
    for (std::uint32_t d = 1; d <= 256; ++d)
        t.distance_small[d - 1] = distance(d);
    // Above 256 every code spans a multiple of 128 distances, so the code is
    // that of the first distance in the 128-block; the extra bits are added on.
    for (std::uint32_t k = 2; k < 256; ++k)
        t.distance_large[k] = distance(k * 128 + 1);
    return t;
}

inline constexpr code_tables codes = make_code_tables();

/// Appends bits least significant first, as deflate packs them.
class bit_writer {
  public:
    explicit bit_writer(unsigned char* out) : out_(out) {}
    void put(std::uint64_t bits, std::uint32_t n) { // n <= 32
        buf_ |= bits << count_;
        count_ += n;
        if (count_ >= 32) {
            for (int k = 0; k < 4; ++k)
                *out_++ = static_cast<unsigned char>(buf_ >> (8 * k));
            buf_ >>= 32;
            count_ -= 32;
        }
    }
    /// Flushes the last partial byte; returns the end of the output.
    unsigned char* finish() {
        while (count_ > 0) {
            *out_++ = static_cast<unsigned char>(buf_);
            buf_ >>= 8;
            count_ = count_ > 8 ? count_ - 8 : 0;
        }
        return out_;
    }

  private:
    unsigned char* out_;
    std::uint64_t buf_ = 0;
    std::uint32_t count_ = 0;
};

inline std::uint32_t load32(const unsigned char* p) {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
}

inline std::uint64_t load64(const unsigned char* p) {
    std::uint64_t v;
    std::memcpy(&v, p, 8);
    return v;
}

/// The most bytes deflate_rows writes for `n` stream bytes: 9 bits a literal
/// at worst, the block header and end code, and a flush.
inline std::size_t deflate_bound(std::size_t n) {
    return n + n / 8 + 16;
}

/// Compresses the scanlines of an image as PNG stores them, each of `rows`
/// rows a filter byte 0 and then its `stride` bytes of `px` (rows adjacent),
/// as one final fixed-Huffman deflate block into `out` (room for
/// deflate_bound((stride + 1) * rows) bytes); returns the end of the output
/// and adds the stream to `adler`.
///
/// The filter is None: a colour-mapped image repeats colours (along a row,
/// from the row above, the background), which LZ77 finds as they are; Sub or
/// Up residuals break those repeats up, and with the fixed Huffman codes a
/// small residual costs as many bits as any byte. On result maps None gives
/// files 40 % smaller than the per-row choice of the smallest residuals, and
/// costs no filtering pass. Neither is the stream copied together: matches
/// lie within one row, where they are and where they copy from (the filter
/// bytes are not in `px`), and their distances count the filter bytes
/// between the two.
inline unsigned char* deflate_rows(const unsigned char* px, std::size_t stride, std::size_t rows,
                                   unsigned char* out, adler32_state& adler) {
    constexpr int hash_bits = 15;
    constexpr std::size_t window = 32768, max_match = 258;
    std::vector<std::uint32_t> head(std::size_t(1) << hash_bits, 0); // offset in px + 1; 0: none
    auto hash = [](std::uint32_t v) { return (v * 2654435761u) >> (32 - hash_bits); };
    bit_writer w(out);
    w.put(1, 1); // BFINAL
    w.put(1, 2); // BTYPE 01: fixed Huffman codes
    for (std::size_t r = 0; r < rows; ++r) {
        const std::size_t row = r * stride, row_end = row + stride;
        adler.zero_byte();
        adler.update(px + row, stride);
        w.put(codes.literal[0].bits, codes.literal[0].length); // filter None
        std::size_t i = row;
        while (i + 4 <= row_end) {
            const std::uint32_t v = load32(px + i);
            const std::uint32_t h = hash(v);
            const std::uint32_t cand = head[h];
            head[h] = static_cast<std::uint32_t>(i + 1);
            std::size_t len = 0, d = 0;
            if (cand != 0 && load32(px + cand - 1) == v) {
                const std::size_t src = cand - 1, src_row = src / stride;
                d = i - src + (r - src_row); // the filter bytes between count
                const std::size_t limit =
                    std::min({max_match, row_end - i, (src_row + 1) * stride - src});
                if (d <= window && limit >= 4) {
                    const unsigned char* a = px + src;
                    const unsigned char* b = px + i;
                    len = 4;
                    while (len + 8 <= limit) {
                        const std::uint64_t x = load64(a + len) ^ load64(b + len);
                        if (x != 0) {
                            len +=
                                static_cast<std::size_t>(std::endian::native == std::endian::little
                                                             ? std::countr_zero(x)
                                                             : std::countl_zero(x)) /
                                8;
                            break;
                        }
                        len += 8;
                    }
                    if (len + 8 > limit)
                        while (len < limit && a[len] == b[len])
                            ++len;
                    len = std::min(len, limit);
                }
            }
            if (len >= 4) {
                const code lc = codes.length[len];
                const code dc =
                    d <= 256 ? codes.distance_small[d - 1] : codes.distance_large[(d - 1) >> 7];
                const std::uint64_t dist_bits =
                    d <= 256 ? dc.bits : dc.bits + (((d - 1) & 127) << 5);
                w.put(lc.bits | dist_bits << lc.length, lc.length + dc.length);
                // The match's last position seeds the next search in it.
                const std::size_t j = i + len - 1;
                if (j + 4 <= row_end)
                    head[hash(load32(px + j))] = static_cast<std::uint32_t>(j + 1);
                i += len;
            } else {
                const code c = codes.literal[px[i]];
                w.put(c.bits, c.length);
                ++i;
            }
        }
        for (; i < row_end; ++i) {
            const code c = codes.literal[px[i]];
            w.put(c.bits, c.length);
        }
    }
    w.put(0, 7); // end of block: symbol 256, seven zero bits
    return w.finish();
}

inline void put_be32(unsigned char* p, std::uint32_t v) {
    p[0] = static_cast<unsigned char>(v >> 24);
    p[1] = static_cast<unsigned char>(v >> 16);
    p[2] = static_cast<unsigned char>(v >> 8);
    p[3] = static_cast<unsigned char>(v);
}

/// The PNG file of an 8-bit RGB image.
inline std::string encode_rgb8(const unsigned char* px, int width, int height) {
    const std::size_t stride = static_cast<std::size_t>(width) * 3;
    const std::size_t rows_size = (stride + 1) * static_cast<std::size_t>(height);
    // Left uninitialised: written before read, and the bound is mostly never touched.
    static constexpr unsigned char signature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    // signature, IHDR (12 + 13), IDAT (12 + zlib), IEND (12)
    const std::size_t zlib_bound = 2 + deflate_bound(rows_size) + 4;
    const std::unique_ptr<unsigned char[]> file(new unsigned char[8 + 25 + 12 + zlib_bound + 12]);
    unsigned char* const base = file.get();
    unsigned char* o = base;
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
    put_be32(o + 21, crc32(o + 4, 17));
    o += 25;
    unsigned char* const idat = o;
    std::memcpy(idat + 4, "IDAT", 4);
    unsigned char* z = idat + 8;
    z[0] = 0x78; // deflate, 32 KiB window
    z[1] = 0x01; // fastest compression; (0x78 << 8 | 0x01) % 31 == 0
    adler32_state adler;
    unsigned char* zend = deflate_rows(px, stride, static_cast<std::size_t>(height), z + 2, adler);
    put_be32(zend, adler.value());
    zend += 4;
    const std::size_t zlen = static_cast<std::size_t>(zend - z);
    put_be32(idat, static_cast<std::uint32_t>(zlen));
    put_be32(zend, crc32(idat + 4, zlen + 4));
    o = zend + 4;
    put_be32(o, 0);
    std::memcpy(o + 4, "IEND", 4);
    put_be32(o + 8, crc32(o + 4, 4));
    o += 12;
    return std::string(reinterpret_cast<const char*>(base), static_cast<std::size_t>(o - base));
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
