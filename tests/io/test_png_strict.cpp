// The PNG files read back by a strict decoder written here from the PNG
// specification (chunk layout, a bitwise CRC-32, the five row filters), with
// zlib's inflate for the stream (which checks its Adler-32): stb_image, used
// by the other tests, ignores the chunk checksums. The pixels of the result
// images are checked against the colour of each map value.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <zlib.h>

#include <dtof/io/file.hpp>
#include <dtof/io/png.hpp>
#include <dtof/io/result.hpp>

#include "temp_dir.hpp"

namespace io = dtof::io;
using dtof_test::temp_dir;

namespace {

std::uint32_t be32(const unsigned char* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
           std::uint32_t{p[3]};
}

// CRC-32 (ISO 3309, reflected polynomial 0xEDB88320), one bit at a time.
std::uint32_t crc32_bitwise(const unsigned char* p, std::size_t n) {
    std::uint32_t c = 0xffffffffu;
    for (std::size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k)
            c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

struct decoded {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb;
    std::vector<unsigned char> stream; ///< the zlib stream, the IDAT chunks joined
    io::rgb8 at(int x, int y) const {
        const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
        return {rgb[i], rgb[i + 1], rgb[i + 2]};
    }
};

int paeth(int a, int b, int c) {
    const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
    return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

// An 8-bit RGB, non-interlaced PNG; every rule broken fails the test.
decoded decode_strict(const std::string& file) {
    const auto* p = reinterpret_cast<const unsigned char*>(file.data());
    const std::size_t n = file.size();
    static constexpr unsigned char signature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    REQUIRE(n >= 8);
    REQUIRE(std::memcmp(p, signature, 8) == 0);
    decoded d;
    std::vector<unsigned char>& stream = d.stream;
    bool seen_ihdr = false, seen_iend = false;
    for (std::size_t at = 8; at < n;) {
        REQUIRE_FALSE(seen_iend); // nothing after IEND
        REQUIRE(n - at >= 12);
        const std::uint32_t len = be32(p + at);
        REQUIRE(len <= n - at - 12);
        const std::string type(reinterpret_cast<const char*>(p + at + 4), 4);
        const unsigned char* data = p + at + 8;
        CHECK(be32(data + len) == crc32_bitwise(p + at + 4, len + 4));
        if (!seen_ihdr) REQUIRE(type == "IHDR");
        if (type == "IHDR") {
            REQUIRE_FALSE(seen_ihdr);
            REQUIRE(len == 13);
            d.width = static_cast<int>(be32(data));
            d.height = static_cast<int>(be32(data + 4));
            CHECK(data[8] == 8);  // bit depth
            CHECK(data[9] == 2);  // RGB
            CHECK(data[10] == 0); // deflate
            CHECK(data[11] == 0); // adaptive filtering
            CHECK(data[12] == 0); // no interlace
            seen_ihdr = true;
        } else if (type == "IDAT") {
            stream.insert(stream.end(), data, data + len);
        } else if (type == "IEND") {
            CHECK(len == 0);
            seen_iend = true;
        } else {
            REQUIRE((type[0] & 0x20) != 0); // unknown chunks must be ancillary
        }
        at += 12 + len;
    }
    REQUIRE(seen_iend);
    REQUIRE(d.width > 0);
    REQUIRE(d.height > 0);
    const std::size_t stride = static_cast<std::size_t>(d.width) * 3;
    std::vector<unsigned char> raw((stride + 1) * static_cast<std::size_t>(d.height) + 1);
    z_stream z{};
    REQUIRE(inflateInit(&z) == Z_OK);
    z.next_in = stream.data();
    z.avail_in = static_cast<uInt>(stream.size());
    z.next_out = raw.data();
    z.avail_out = static_cast<uInt>(raw.size());
    const int rc = inflate(&z, Z_FINISH);
    const std::size_t produced = z.total_out;
    const uInt left_in = z.avail_in;
    inflateEnd(&z);
    REQUIRE(rc == Z_STREAM_END);         // complete, Adler-32 correct
    CHECK(left_in == 0);                 // nothing after the stream
    REQUIRE(produced == raw.size() - 1); // exactly the scanlines
    d.rgb.assign(stride * static_cast<std::size_t>(d.height), 0);
    for (int y = 0; y < d.height; ++y) {
        const unsigned char* s = &raw[static_cast<std::size_t>(y) * (stride + 1)];
        const int filter = s[0];
        REQUIRE(filter <= 4);
        unsigned char* out = &d.rgb[static_cast<std::size_t>(y) * stride];
        const unsigned char* up = y > 0 ? out - stride : nullptr;
        for (std::size_t i = 0; i < stride; ++i) {
            const int a = i >= 3 ? out[i - 3] : 0, b = up ? up[i] : 0,
                      c = up && i >= 3 ? up[i - 3] : 0;
            const int pred = filter == 0   ? 0
                             : filter == 1 ? a
                             : filter == 2 ? b
                             : filter == 3 ? (a + b) / 2
                                           : paeth(a, b, c);
            out[i] = static_cast<unsigned char>(s[1 + i] + pred);
        }
    }
    return d;
}

} // namespace

TEST_CASE("png strict: encoded images decode to their pixels, every checksum right") {
    // Row counts across the encoder's 64 KiB input blocks: one row per block
    // (rows wider than a block), many rows with a partial last block, and
    // rows of a single pixel.
    unsigned state = 11;
    auto next = [&] { return state = state * 1664525u + 1013904223u; };
    struct shape {
        int w, h, kind;
    };
    for (const shape s : {shape{1, 1, 0}, shape{700, 100, 0}, shape{700, 100, 1},
                          shape{25000, 3, 0}, shape{1, 70000, 1}, shape{640, 480, 2}}) {
        CAPTURE(s.w);
        CAPTURE(s.h);
        io::rgb_image img(s.w, s.h, {255, 255, 255});
        for (std::size_t i = 0; i < img.pixels.size(); ++i) {
            const unsigned r = next() >> 9;
            img.pixels[i] = static_cast<std::uint8_t>(s.kind == 0   ? r
                                                      : s.kind == 1 ? (r % 5 == 0 ? r : 40)
                                                                    : (i / 3) % 251);
        }
        const decoded d = decode_strict(io::encode_png(img));
        CHECK(d.width == s.w);
        CHECK(d.height == s.h);
        CHECK(d.rgb == img.pixels);
        // The stream is the one zlib makes of the whole image at once (level
        // 1, filter None on every row): feeding it in blocks changes nothing.
        const std::size_t stride = static_cast<std::size_t>(s.w) * 3;
        std::vector<unsigned char> rows;
        for (int y = 0; y < s.h; ++y) {
            rows.push_back(0);
            rows.insert(rows.end(), img.pixels.begin() + static_cast<std::ptrdiff_t>(y * stride),
                        img.pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * stride));
        }
        uLongf len = compressBound(static_cast<uLong>(rows.size()));
        std::vector<unsigned char> once(len);
        REQUIRE(compress2(once.data(), &len, rows.data(), static_cast<uLong>(rows.size()), 1) ==
                Z_OK);
        once.resize(len);
        CHECK(d.stream == once);
    }
}

TEST_CASE("png strict: the result folder's images show each value's colour") {
    // A 64 x 48 result with known ranges: every map pixel, upscaled, is the
    // colour of its value (NaN grey), and the files decode strictly.
    const int w = 64, h = 48;
    io::result_maps m;
    auto fill = [&](auto f) {
        dtof::image_buffer<float> b(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                b.pixels[static_cast<std::size_t>(y) * w + x] = f(x, y);
        return b;
    };
    const float nan = std::numeric_limits<float>::quiet_NaN();
    m.velocity_mps = fill([&](int x, int y) { return (x + y) % 17 == 0 ? nan : 0.1f * (x - 32); });
    m.depth_m = fill([](int x, int y) { return 1.0f + 0.01f * static_cast<float>(x * y % 97); });
    m.amplitude = fill([](int x, int y) { return static_cast<float>((x * 7 + y * 13) % 200); });
    io::result_images images;
    images.velocity_range = io::display_range{-3.0, 3.0};
    images.depth_range = io::display_range{1.0, 1.9};
    images.amplitude_range = io::display_range{0.0, 150.0};
    temp_dir tmp;
    io::write_result(tmp / "res", m, nlohmann::json::object(), images);

    struct view {
        const char* file;
        const dtof::image_buffer<float>* data;
        io::colormap map;
        io::display_range range;
    };
    for (const view v :
         {view{"velocity.png", &m.velocity_mps, io::colormap::diverging_blue_red,
               *images.velocity_range},
          view{"depth.png", &m.depth_m, io::colormap::viridis, *images.depth_range},
          view{"amplitude.png", &m.amplitude, io::colormap::viridis, *images.amplitude_range}}) {
        CAPTURE(v.file);
        const decoded d = decode_strict(io::read_file(tmp / "res" / v.file));
        // Where the image sits: the layout of the same rendering.
        const io::map_layout L =
            io::render_map(v.data->pixels, w, h, {v.map, v.range, "x", images.scale}).layout;
        REQUIRE(L.image_x + L.image_w <= d.width);
        REQUIRE(L.image_y + L.image_h <= d.height);
        int wrong = 0;
        for (int y = 0; y < L.image_h; ++y)
            for (int x = 0; x < L.image_w; ++x) {
                const float value =
                    v.data->pixels[static_cast<std::size_t>(y / L.scale) * w + x / L.scale];
                const io::rgb8 want = io::colour_of(v.map, value, v.range.lo, v.range.hi);
                wrong += d.at(L.image_x + x, L.image_y + y) == want ? 0 : 1;
            }
        CHECK(wrong == 0);
        // Just outside the image: the white background.
        CHECK(d.at(L.image_x - 1, L.image_y) == io::rgb8{255, 255, 255});
    }
}

TEST_CASE("png strict: the sheet shows each map and every pixel's reason in its colour") {
    const int w = 40, h = 30;
    io::result_maps m;
    auto fill = [&](auto f) {
        dtof::image_buffer<float> b(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                b.pixels[static_cast<std::size_t>(y) * w + x] = f(x, y);
        return b;
    };
    m.velocity_mps = fill([](int x, int) { return 0.2f * static_cast<float>(x - 20); });
    m.depth_m = fill([](int, int y) { return 1.0f + 0.02f * static_cast<float>(y); });
    m.amplitude = fill([](int x, int y) { return static_cast<float>(x + y); });
    m.velocity_sigma_mps = fill([](int x, int) { return 0.5f + 0.01f * static_cast<float>(x); });
    m.reason = dtof::image_buffer<std::uint8_t>(w, h, std::uint8_t{0});
    for (std::size_t i = 0; i < m.reason.pixels.size(); ++i)
        m.reason.pixels[i] = static_cast<std::uint8_t>((i / 7) % dtof::pixel_reason_count);
    io::result_images images;
    images.velocity_range = io::display_range{-4.0, 4.0};
    images.notes = {"a note"};
    temp_dir tmp;
    io::write_result(tmp / "res", m, nlohmann::json::object(), images);
    const decoded d = decode_strict(io::read_file(tmp / "res" / io::sheet_file));

    // The same sheet rendered here says where the panels are; the file's
    // pixels there are the colours of the values (ranges: the user's for
    // velocity, from the data for the others, as the single-map PNGs).
    io::sheet_parts parts{w, h, {}, m.reason.pixels, images.notes, "result"};
    const io::display_range ranges[] = {
        *images.velocity_range, io::auto_range(m.depth_m.pixels, io::range_kind::percentile),
        io::auto_range(m.amplitude.pixels, io::range_kind::from_zero),
        io::auto_range(m.velocity_sigma_mps.pixels, io::range_kind::from_zero)};
    const dtof::image_buffer<float>* data[] = {&m.velocity_mps, &m.depth_m, &m.amplitude,
                                               &m.velocity_sigma_mps};
    const io::colormap maps[] = {io::colormap::diverging_blue_red, io::colormap::viridis,
                                 io::colormap::viridis, io::colormap::viridis};
    for (int k = 0; k < 4; ++k)
        parts.maps.push_back({data[k]->pixels, {maps[k], ranges[k], "x"}});
    const io::rendered_sheet sheet = io::render_sheet(parts);
    REQUIRE(sheet.image.width == d.width);
    REQUIRE(sheet.image.height == d.height);
    REQUIRE(sheet.panels.size() == 5);
    for (int k = 0; k < 5; ++k) {
        CAPTURE(k);
        const auto& p = sheet.panels[static_cast<std::size_t>(k)];
        const auto& L = p.layout;
        CHECK(L.image_w == w * L.scale);
        int wrong = 0;
        for (int y = 0; y < L.image_h; ++y)
            for (int x = 0; x < L.image_w; ++x) {
                const std::size_t i = static_cast<std::size_t>(y / L.scale) * w + x / L.scale;
                const io::rgb8 want =
                    k < 4 ? io::colour_of(maps[k], data[k]->pixels[i], ranges[k].lo, ranges[k].hi)
                          : io::reason_colours[m.reason.pixels[i]];
                wrong += d.at(p.x + L.image_x + x, p.y + L.image_y + y) == want ? 0 : 1;
            }
        CHECK(wrong == 0);
    }
    // The velocity panel agrees with velocity.png, pixel for pixel.
    const decoded v = decode_strict(io::read_file(tmp / "res" / "velocity.png"));
    const io::map_layout Lv =
        io::render_map(m.velocity_mps.pixels, w, h, {maps[0], ranges[0], "x", 0}).layout;
    const auto& p0 = sheet.panels[0];
    int differ = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            differ += v.at(Lv.image_x + x * Lv.scale, Lv.image_y + y * Lv.scale) ==
                              d.at(p0.x + p0.layout.image_x + x * p0.layout.scale,
                                   p0.y + p0.layout.image_y + y * p0.layout.scale)
                          ? 0
                          : 1;
    CHECK(differ == 0);
    // With the velocity before denoising: six panels, the raw one first in
    // the velocity range, so both compare by colour.
    dtof::image_buffer<float> raw = m.velocity_mps;
    for (auto& x : raw.pixels)
        x = 3.0f * x + 1.0f;
    io::detail::write_result_parts(
        tmp / "res_raw", {m, m.velocity_sigma_mps, m.depth_sigma_m, m.reason.pixels, w, h, &raw},
        nlohmann::json::object(), images, true);
    const decoded dr = decode_strict(io::read_file(tmp / "res_raw" / io::sheet_file));
    io::sheet_parts with_raw = parts;
    with_raw.maps.insert(with_raw.maps.begin(), {raw.pixels, {maps[0], ranges[0], "x"}});
    const io::rendered_sheet sr = io::render_sheet(with_raw);
    REQUIRE(sr.panels.size() == 6);
    {
        const auto& p = sr.panels[0];
        int wrong = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                wrong +=
                    dr.at(p.x + p.layout.image_x + x * p.layout.scale,
                          p.y + p.layout.image_y + y * p.layout.scale) ==
                            io::colour_of(maps[0], raw.pixels[static_cast<std::size_t>(y) * w + x],
                                          ranges[0].lo, ranges[0].hi)
                        ? 0
                        : 1;
        CHECK(wrong == 0);
    }

    // A result written without the sheet has none.
    images.sheet = false;
    io::write_result(tmp / "res2", m, nlohmann::json::object(), images);
    CHECK_FALSE(std::filesystem::exists(tmp / "res2" / io::sheet_file));
}
