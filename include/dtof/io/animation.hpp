#pragma once
// Animated PNG (APNG): frames of equal size played at a frame rate, which
// browsers play and other PNG viewers show as its first frame. Built on the
// PNG writer (png.hpp): every frame is encoded as a PNG there, and its
// compressed image data is reframed as APNG asks: acTL (frame count, loops)
// after IHDR, then per frame an fcTL (size, delay, disposal) followed by the
// data, as IDAT for the first frame (the default image) and as fdAT with a
// sequence number for the others. No new dependency: zlib is already used.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "colormap.hpp"
#include "error.hpp"
#include "file.hpp"
#include "png.hpp"

namespace dtof::io {

/// A frame's display time as APNG stores it: delay_num / delay_den seconds.
struct apng_delay {
    std::uint16_t num = 1;
    std::uint16_t den = 10;
};

/// The closest 16-bit fraction to 1 / frames_per_second [s] (exact for every
/// integer rate up to 65535 and for rates such as 29.97 = 30000 / 1001).
inline apng_delay apng_delay_of(double frames_per_second) {
    if (!(frames_per_second > 0.0) || !std::isfinite(frames_per_second))
        throw io_error("animation: the frame rate must be positive, got " +
                       std::to_string(frames_per_second));
    const double seconds = 1.0 / frames_per_second;
    apng_delay best{65535, 1};
    double best_error = std::fabs(65535.0 - seconds);
    for (std::uint32_t den = 1; den <= 65535 && best_error > 0.0; ++den) {
        const double num = std::round(seconds * den);
        if (num < 1.0 || num > 65535.0) continue;
        const double error = std::fabs(num / den - seconds);
        if (error < best_error * (1.0 - 1e-12)) {
            best = {static_cast<std::uint16_t>(num), static_cast<std::uint16_t>(den)};
            best_error = error;
        }
    }
    return best;
}

namespace detail {

struct png_chunk {
    std::string_view type;
    std::string_view data;
};

/// The chunks of a PNG file as png.hpp writes it (checked, not trusted).
inline std::vector<png_chunk> png_chunks(std::string_view file) {
    static constexpr unsigned char signature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    if (file.size() < 8 || std::memcmp(file.data(), signature, 8) != 0)
        throw io_error("animation: a frame's PNG has no PNG signature");
    std::vector<png_chunk> out;
    std::size_t at = 8;
    while (at + 12 <= file.size()) {
        const auto* p = reinterpret_cast<const unsigned char*>(file.data() + at);
        const std::size_t n = (std::size_t{p[0]} << 24) | (std::size_t{p[1]} << 16) |
                              (std::size_t{p[2]} << 8) | std::size_t{p[3]};
        if (n > file.size() - at - 12) break;
        out.push_back({file.substr(at + 4, 4), file.substr(at + 8, n)});
        at += 12 + n;
    }
    if (at != file.size() || out.empty() || out.back().type != "IEND")
        throw io_error("animation: a frame's PNG is not a whole chunk sequence");
    return out;
}

/// Appends a chunk: length, type, data, CRC of type and data.
inline void put_chunk(std::string& file, std::string_view type, std::string_view data) {
    unsigned char len[4];
    png_zlib::put_be32(len, static_cast<std::uint32_t>(data.size()));
    file.append(reinterpret_cast<const char*>(len), 4);
    const std::size_t start = file.size();
    file.append(type);
    file.append(data);
    unsigned char crc[4];
    png_zlib::put_be32(
        crc, png_zlib::chunk_crc(reinterpret_cast<const unsigned char*>(file.data() + start),
                                 file.size() - start));
    file.append(reinterpret_cast<const char*>(crc), 4);
}

inline std::string be32(std::uint32_t v) {
    unsigned char b[4];
    png_zlib::put_be32(b, v);
    return std::string(reinterpret_cast<const char*>(b), 4);
}

inline std::string be16(std::uint16_t v) {
    const char b[2] = {static_cast<char>(v >> 8), static_cast<char>(v & 0xff)};
    return std::string(b, 2);
}

} // namespace detail

/// The APNG file of `frames` (equal sizes), each shown for 1 / frames_per_second,
/// repeated `loops` times (0: for ever). Every frame replaces the whole
/// canvas (fcTL: offset 0, dispose none, blend source).
inline std::string encode_apng(std::span<const rgb_image> frames, double frames_per_second,
                               std::uint32_t loops = 0) {
    if (frames.empty()) throw io_error("animation: no frames");
    const apng_delay delay = apng_delay_of(frames_per_second);
    const int w = frames[0].width, h = frames[0].height;
    for (std::size_t i = 1; i < frames.size(); ++i)
        if (frames[i].width != w || frames[i].height != h)
            throw io_error("animation: frame " + std::to_string(i) + " is " +
                           std::to_string(frames[i].width) + " x " +
                           std::to_string(frames[i].height) + ", frame 0 " + std::to_string(w) +
                           " x " + std::to_string(h) + " (the frames must have one size)");
    static constexpr char signature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
    std::string file(signature, 8);
    std::uint32_t sequence = 0; // fcTL and fdAT share one numbering
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const std::string png = encode_png(frames[i]);
        const auto chunks = detail::png_chunks(png);
        if (i == 0) {
            if (chunks.front().type != "IHDR")
                throw io_error("animation: a frame's PNG does not start with IHDR");
            detail::put_chunk(file, "IHDR", chunks.front().data);
            detail::put_chunk(file, "acTL",
                              detail::be32(static_cast<std::uint32_t>(frames.size())) +
                                  detail::be32(loops));
        }
        const std::string fctl = detail::be32(sequence++) +
                                 detail::be32(static_cast<std::uint32_t>(w)) +
                                 detail::be32(static_cast<std::uint32_t>(h)) + detail::be32(0) +
                                 detail::be32(0) + detail::be16(delay.num) +
                                 detail::be16(delay.den) + std::string(1, '\0') // dispose: none
                                 + std::string(1, '\0');                        // blend: source
        detail::put_chunk(file, "fcTL", fctl);
        for (const auto& c : chunks) {
            if (c.type != "IDAT") continue;
            if (i == 0)
                detail::put_chunk(file, "IDAT", c.data);
            else
                detail::put_chunk(file, "fdAT", detail::be32(sequence++) + std::string(c.data));
        }
    }
    detail::put_chunk(file, "IEND", {});
    return file;
}

/// Writes an APNG file (replaced atomically).
inline void write_apng(const std::filesystem::path& path, std::span<const rgb_image> frames,
                       double frames_per_second, std::uint32_t loops = 0) {
    std::string bytes;
    try {
        bytes = encode_apng(frames, frames_per_second, loops);
    } catch (const io_error& e) {
        throw io_error(path.string() + ": " + e.what());
    }
    write_file_atomically(path, {bytes});
}

/// Colour-mapped maps (row-major, width x height each) as the frames of one
/// animation: every frame drawn with `style` (one range for all, so that a
/// colour means the same value in every frame), padded with the background
/// to the largest frame (a frame with invalid pixels has a legend more).
inline std::vector<rgb_image> render_map_frames(std::span<const std::span<const float>> maps,
                                                int width, int height, const map_style& style) {
    std::vector<rgb_image> frames;
    int w = 0, h = 0;
    for (const auto& m : maps) {
        frames.push_back(render_map(m, width, height, style).image);
        w = std::max(w, frames.back().width);
        h = std::max(h, frames.back().height);
    }
    for (auto& f : frames) {
        if (f.width == w && f.height == h) continue;
        rgb_image padded(w, h, detail::background);
        for (int y = 0; y < f.height; ++y)
            std::memcpy(&padded.pixels[std::size_t(y) * w * 3],
                        &f.pixels[std::size_t(y) * f.width * 3], std::size_t(f.width) * 3);
        f = std::move(padded);
    }
    return frames;
}

/// One display range for several maps: auto_range over all their values.
inline display_range common_range(std::span<const std::span<const float>> maps, range_kind kind,
                                  double clip_percent = 1.0) {
    std::vector<float> all;
    for (const auto& m : maps)
        all.insert(all.end(), m.begin(), m.end());
    return auto_range(all, kind, clip_percent);
}

} // namespace dtof::io
