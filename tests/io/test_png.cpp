// Colour maps and PNG output: the maps' defining colours against published
// values, robust limits against hand-computed percentiles, and PNG files read
// back with stb_image.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <dtof/io/png.hpp>
// The program's own stb_image_write declarations after the header (implemented
// in png_second_tu.cpp).
#include <stb_image_write.h>

#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include "temp_dir.hpp"

namespace io = dtof::io;
using dtof_test::temp_dir;

bool second_tu_write_map(const std::string& path);
bool second_tu_own_stb(const std::string& path);

namespace {

struct loaded {
    int w = 0, h = 0;
    std::vector<unsigned char> rgb;
    io::rgb8 at(int x, int y) const {
        const std::size_t i = (static_cast<std::size_t>(y) * w + x) * 3;
        return {rgb[i], rgb[i + 1], rgb[i + 2]};
    }
};

loaded load_png(const std::filesystem::path& p) {
    loaded out;
    int n = 0;
    unsigned char* data = stbi_load(p.string().c_str(), &out.w, &out.h, &n, 3);
    REQUIRE(data != nullptr);
    out.rgb.assign(data, data + static_cast<std::size_t>(out.w) * out.h * 3);
    stbi_image_free(data);
    return out;
}

/// The finite values of v, and their magnitudes, each sorted: what auto_range ranks.
std::pair<std::vector<double>, std::vector<double>> sorted_finite(const std::vector<float>& v) {
    std::vector<double> sorted, sorted_abs;
    for (float x : v)
        if (std::isfinite(x)) {
            sorted.push_back(x);
            sorted_abs.push_back(std::fabs(x));
        }
    std::sort(sorted.begin(), sorted.end());
    std::sort(sorted_abs.begin(), sorted_abs.end());
    return {sorted, sorted_abs};
}

/// The nearest-rank q-quantile of sorted values.
double rank(const std::vector<double>& s, double q) {
    return s[static_cast<std::size_t>(std::lround(q * static_cast<double>(s.size() - 1)))];
}

bool near(io::rgb8 a, io::rgb8 b, int tol = 1) {
    return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

} // namespace

TEST_CASE("colormap: viridis ends and middle are matplotlib's") {
    // matplotlib viridis(0), viridis(0.5), viridis(1) times 255.
    CHECK(io::colour_at(io::colormap::viridis, 0.0) == io::rgb8{68, 1, 84});
    CHECK(near(io::colour_at(io::colormap::viridis, 0.5), {33, 145, 140}));
    CHECK(io::colour_at(io::colormap::viridis, 1.0) == io::rgb8{253, 231, 37});
    // Lightness increases monotonically (the sum of channels as a proxy is not
    // monotone; the green channel, which dominates luminance, is).
    int last_g = -1;
    for (int i = 0; i <= 100; ++i) {
        const auto c = io::colour_at(io::colormap::viridis, i / 100.0);
        CHECK(c.g >= last_g);
        last_g = c.g;
    }
}

TEST_CASE("colormap: the diverging map is neutral at zero and blue/red at the ends") {
    const auto mid = io::colour_of(io::colormap::diverging_blue_red, 0.0, -2.0, 2.0);
    CHECK(mid.r >= 240);
    CHECK(mid.g >= 240);
    CHECK(mid.b >= 240);
    CHECK(std::abs(mid.r - mid.b) <= 4);
    const auto lo = io::colour_of(io::colormap::diverging_blue_red, -2.0, -2.0, 2.0);
    const auto hi = io::colour_of(io::colormap::diverging_blue_red, 2.0, -2.0, 2.0);
    // ColorBrewer RdBu's ends: #053061 away from the camera, #67001f towards it.
    CHECK(lo == io::rgb8{5, 48, 97});
    CHECK(hi == io::rgb8{103, 0, 31});
    CHECK(lo.b > lo.r + 80); // blue
    CHECK(hi.r > hi.b + 50); // red
    // Lightness (channel sum as a proxy) rises towards zero from both sides.
    int last_blue = -1, last_red = -1;
    for (int i = 0; i <= 50; ++i) {
        const auto c = io::colour_at(io::colormap::diverging_blue_red, i / 100.0);
        const auto d = io::colour_at(io::colormap::diverging_blue_red, 1.0 - i / 100.0);
        CHECK(c.r + c.g + c.b >= last_blue);
        CHECK(d.r + d.g + d.b >= last_red);
        last_blue = c.r + c.g + c.b;
        last_red = d.r + d.g + d.b;
    }
    // Out of range clamps, NaN is the grey neither map has.
    CHECK(io::colour_of(io::colormap::diverging_blue_red, 99.0, -2.0, 2.0) == hi);
    CHECK(io::colour_of(io::colormap::viridis, -std::numeric_limits<double>::infinity(), 0.0,
                        1.0) == io::rgb8{68, 1, 84});
    CHECK(io::colour_of(io::colormap::viridis, std::nan(""), 0.0, 1.0) == io::rgb8{128, 128, 128});
    for (int i = 0; i <= 100; ++i) {
        CHECK(io::colour_at(io::colormap::viridis, i / 100.0) != io::nan_colour);
        CHECK(io::colour_at(io::colormap::diverging_blue_red, i / 100.0) != io::nan_colour);
    }
}

TEST_CASE("colormap: robust automatic limits") {
    std::vector<float> v;
    for (int i = 1; i <= 100; ++i)
        v.push_back(static_cast<float>(i));
    v.push_back(std::numeric_limits<float>::quiet_NaN());
    v.push_back(std::numeric_limits<float>::infinity());
    v.push_back(1e9f); // an outlier: 101 finite values now
    // Nearest rank on 101 sorted finite values: index round(0.01 * 100) = 1 and round(0.99 * 100)
    // = 99.
    const auto p = io::auto_range(v, io::range_kind::percentile);
    CHECK(p.lo == 2.0);
    CHECK(p.hi == 100.0);
    const auto z = io::auto_range(v, io::range_kind::from_zero);
    CHECK(z.lo == 0.0);
    CHECK(z.hi == 100.0);
    const std::vector<float> s{-5.0f, -1.0f, 0.0f, 2.0f, 3.0f};
    const auto sym = io::auto_range(s, io::range_kind::symmetric, 0.0);
    CHECK(sym.lo == -5.0);
    CHECK(sym.hi == 5.0);
    const std::vector<float> none{std::nanf(""), std::nanf("")};
    CHECK(io::auto_range(none, io::range_kind::percentile).hi == 1.0);
    CHECK(io::auto_range(none, io::range_kind::symmetric).lo == -1.0);
    const std::vector<float> constant(10, 4.0f);
    const auto c = io::auto_range(constant, io::range_kind::percentile);
    CHECK(c.lo == 2.0);
    CHECK(c.hi == 6.0);
    const std::vector<float> zeros(10, 0.0f);
    CHECK(io::auto_range(zeros, io::range_kind::symmetric).hi == 1.0);
}

TEST_CASE("colormap: automatic limits are nearest-rank percentiles of a full sort") {
    // Many values, with duplicates and non-finite ones, against a sorted copy.
    std::vector<float> v;
    unsigned state = 12345;
    auto next = [&] { return state = state * 1103515245u + 12345u; };
    for (int i = 0; i < 5000; ++i)
        v.push_back(static_cast<float>(static_cast<int>(next() >> 16) % 700 - 300) * 0.25f);
    v.push_back(std::numeric_limits<float>::quiet_NaN());
    v.push_back(-std::numeric_limits<float>::infinity());
    for (double clip : {0.0, 0.5, 1.0, 5.0, 25.0, 49.0}) {
        const auto [sorted, sorted_abs] = sorted_finite(v);
        const double p = clip / 100.0;
        const auto r = io::auto_range(v, io::range_kind::percentile, clip);
        CHECK(r.lo == rank(sorted, p));
        CHECK(r.hi == rank(sorted, 1.0 - p));
        CHECK(io::auto_range(v, io::range_kind::from_zero, clip).hi == rank(sorted, 1.0 - p));
        CHECK(io::auto_range(v, io::range_kind::symmetric, clip).hi == rank(sorted_abs, 1.0 - p));
    }
}

TEST_CASE("colormap: automatic limits of large maps match a full sort") {
    // Enough values to spread over many histogram buckets of the rank search
    // or to crowd into one: a wide spread of magnitudes and signs, a narrow
    // band (one bucket), signed zeros and ties, with NaN and infinities.
    unsigned state = 99;
    auto next = [&] { return state = state * 1664525u + 1013904223u; };
    const float inf = std::numeric_limits<float>::infinity();
    for (int kind = 0; kind < 3; ++kind) {
        std::vector<float> v;
        for (int i = 0; i < 200000; ++i) {
            const double u = static_cast<double>(next() >> 8) / 16777216.0;
            const float x = kind == 0
                                ? static_cast<float>((u - 0.3) * std::pow(10.0, 8.0 * u - 4.0))
                            : kind == 1 ? static_cast<float>(1.5 + 1e-3 * u)
                                        : (i % 3 == 0 ? -0.0f : static_cast<float>(i % 7) - 3.0f);
            v.push_back(i % 1000 == 0 ? std::nanf("") : i % 1001 == 0 ? -inf : x);
        }
        const auto [sorted, sorted_abs] = sorted_finite(v);
        for (double clip : {0.0, 1.0, 10.0}) {
            CAPTURE(kind);
            CAPTURE(clip);
            const double p = clip / 100.0;
            const auto r = io::auto_range(v, io::range_kind::percentile, clip);
            if (r.hi > r.lo && rank(sorted, 1.0 - p) > rank(sorted, p)) {
                CHECK(r.lo == rank(sorted, p));
                CHECK(r.hi == rank(sorted, 1.0 - p));
            }
            const auto z = io::auto_range(v, io::range_kind::from_zero, clip);
            if (rank(sorted, 1.0 - p) > 0) CHECK(z.hi == rank(sorted, 1.0 - p));
            const auto sym = io::auto_range(v, io::range_kind::symmetric, clip);
            if (rank(sorted_abs, 1.0 - p) > 0) CHECK(sym.hi == rank(sorted_abs, 1.0 - p));
        }
    }
}

TEST_CASE("colormap: colours are the rounded interpolation of the tables") {
    // The reference: std::lround of the linear interpolation between entries.
    auto reference = [](io::colormap map, double t) {
        const std::span<const std::uint32_t> table = io::detail::table_of(map);
        const double x = std::clamp(t, 0.0, 1.0) * static_cast<double>(table.size() - 1);
        const std::size_t i = std::min(static_cast<std::size_t>(x), table.size() - 2);
        const double f = x - static_cast<double>(i);
        auto channel = [&](int shift) {
            const double a = static_cast<double>((table[i] >> shift) & 0xff);
            const double b = static_cast<double>((table[i + 1] >> shift) & 0xff);
            return static_cast<std::uint8_t>(std::lround(a + (b - a) * f));
        };
        return io::rgb8{channel(16), channel(8), channel(0)};
    };
    for (auto map : {io::colormap::viridis, io::colormap::diverging_blue_red}) {
        for (int i = -10; i <= 10010; ++i) {
            const double t = i / 10000.0;
            REQUIRE(io::colour_at(map, t) == reference(map, t));
        }
        // Halfway between entries (ties round up, as lround does).
        const double n = static_cast<double>(io::detail::table_of(map).size() - 1);
        for (int k = 0; k < static_cast<int>(n); ++k)
            CHECK(io::colour_at(map, (k + 0.5) / n) == reference(map, (k + 0.5) / n));
        // A row of values colours as colour_of colours each, repeated.
        const std::vector<float> row{-1.0f, 0.0f, 0.25f, std::nanf(""), 1.0f, 3.0f};
        std::vector<std::uint8_t> out(row.size() * 2 * 3);
        io::detail::colour_row(map, row.data(), row.size(), -0.5, 2.0, 2, out.data());
        for (std::size_t x = 0; x < row.size(); ++x) {
            const io::rgb8 c = io::colour_of(map, row[x], -0.5, 2.0);
            for (std::size_t k = 0; k < 2; ++k) {
                const std::size_t o = (2 * x + k) * 3;
                CHECK(io::rgb8{out[o], out[o + 1], out[o + 2]} == c);
            }
        }
    }
}

TEST_CASE("png: the encoder's files decode to their pixels") {
    // The chunk checksum: the standard check value of CRC-32.
    const std::string digits = "123456789";
    CHECK(io::detail::png_zlib::chunk_crc(reinterpret_cast<const unsigned char*>(digits.data()),
                                          digits.size()) == 0xcbf43926u);

    // Images decode to exactly their pixels: noise (literals), few values
    // (short matches), one colour (long matches), sparse dots, and rows wider
    // than the 32 KiB window.
    unsigned state = 7;
    auto next = [&] { return state = state * 1103515245u + 12345u; };
    struct shape {
        int w, h, kind;
    };
    for (const shape s :
         {shape{1, 1, 0}, shape{2, 1, 1}, shape{97, 31, 0}, shape{64, 64, 1}, shape{200, 50, 2},
          shape{333, 40, 3}, shape{12000, 3, 3}, shape{11000, 4, 1}}) {
        io::rgb_image img(s.w, s.h, {255, 255, 255});
        for (auto& b : img.pixels) {
            const unsigned r = next() >> 8;
            b = static_cast<std::uint8_t>(s.kind == 0   ? r
                                          : s.kind == 1 ? r % 3
                                          : s.kind == 2 ? 200
                                                        : (r % 97 == 0 ? r : 9));
        }
        const std::string png = io::encode_png(img);
        int w = 0, h = 0, n = 0;
        unsigned char* data = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(png.data()),
                                                    static_cast<int>(png.size()), &w, &h, &n, 3);
        REQUIRE(data != nullptr);
        CHECK(w == s.w);
        CHECK(h == s.h);
        CHECK(std::memcmp(data, img.pixels.data(), img.pixels.size()) == 0);
        stbi_image_free(data);
    }
}

TEST_CASE("png: nice ticks") {
    auto texts = [](double lo, double hi) {
        std::vector<std::string> t;
        for (const auto& k : io::detail::nice_ticks(lo, hi))
            t.push_back(k.text);
        return t;
    };
    CHECK(texts(-2.0, 2.0) == std::vector<std::string>{"-2", "-1", "0", "1", "2"});
    CHECK(texts(0.0, 0.5) == std::vector<std::string>{"0.0", "0.1", "0.2", "0.3", "0.4", "0.5"});
    CHECK(texts(1.3, 4.7) == std::vector<std::string>{"2", "3", "4"});
    CHECK(texts(1.3, 3.7) == std::vector<std::string>{"1.5", "2.0", "2.5", "3.0", "3.5"});
    CHECK(texts(-0.3, 0.3) ==
          std::vector<std::string>{"-0.3", "-0.2", "-0.1", "0.0", "0.1", "0.2", "0.3"});
    CHECK(texts(0.0, 1000.0) == std::vector<std::string>{"0", "250", "500", "750", "1000"});
    CHECK(texts(1.0, 1.0).empty());
}

TEST_CASE("png: a colour-mapped image reads back with its size, colours and colour bar") {
    temp_dir tmp;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    // 3 x 2: lo, middle, hi / NaN, lo, hi
    const std::vector<float> v{0.0f, 5.0f, 10.0f, nan, 0.0f, 10.0f};
    const io::map_style style{io::colormap::viridis, {0.0, 10.0}, "depth [m]", 7};
    const auto r = io::render_map(v, 3, 2, style);
    const auto& L = r.layout;
    CHECK(L.scale == 7);
    CHECK(L.image_w == 21);
    CHECK(L.image_h == 14);
    CHECK(r.image.width > L.bar_x + L.bar_w); // the bar and its labels are beside the image
    CHECK(L.bar_x > L.image_x + L.image_w);

    const auto file = tmp / "depth.png";
    io::write_colormapped_png(file, v, 3, 2, io::colormap::viridis, 0.0, 10.0, "depth [m]", 7);
    const auto png = load_png(file);
    CHECK(png.w == r.image.width);
    CHECK(png.h == r.image.height);
    CHECK(png.rgb == r.image.pixels);
    // Every image pixel is a 7 x 7 block of its colour.
    auto pixel = [&](int x, int y, int dx = 3, int dy = 3) {
        return png.at(L.image_x + 7 * x + dx, L.image_y + 7 * y + dy);
    };
    CHECK(pixel(0, 0) == io::rgb8{68, 1, 84});
    CHECK(pixel(0, 0, 0, 0) == io::rgb8{68, 1, 84});
    CHECK(pixel(0, 0, 6, 6) == io::rgb8{68, 1, 84});
    CHECK(near(pixel(1, 0), {33, 145, 140}));
    CHECK(pixel(2, 0) == io::rgb8{253, 231, 37});
    CHECK(pixel(0, 1) == io::rgb8{128, 128, 128});
    CHECK(pixel(2, 1) == io::rgb8{253, 231, 37});
    // The bar runs from hi (top) to lo (bottom).
    CHECK(png.at(L.bar_x + L.bar_w / 2, L.bar_y) == io::rgb8{253, 231, 37});
    CHECK(png.at(L.bar_x + L.bar_w / 2, L.bar_y + L.bar_h - 1) == io::rgb8{68, 1, 84});
    // Text: dark pixels right of the bar (tick labels) and above the image (the unit).
    auto dark_pixels = [&](int x0, int y0, int x1, int y1) {
        int n = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const auto c = png.at(x, y);
                n += c.r < 60 && c.g < 60 && c.b < 60;
            }
        return n;
    };
    CHECK(dark_pixels(L.bar_x + L.bar_w + 1, 0, png.w, png.h) > 40);
    CHECK(dark_pixels(0, 0, png.w, L.image_y - 1) > 40);
    CHECK(dark_pixels(L.image_x, L.image_y, L.image_x + L.image_w, L.image_y + L.image_h) == 0);
}

TEST_CASE("png: velocity map, automatic scale, and errors") {
    temp_dir tmp;
    std::vector<float> v(160 * 120, 0.0f);
    v[0] = -1.0f;
    v[1] = 1.0f;
    const auto r = io::render_map(
        v, 160, 120, {io::colormap::diverging_blue_red, {-1.0, 1.0}, "velocity [m/s]", 0});
    CHECK(r.layout.scale == 3); // 160 x 120 becomes 480 x 360
    CHECK(r.layout.text_scale == 2);
    const auto zero = r.image.at(r.layout.image_x + 3 * 80, r.layout.image_y + 3 * 60);
    CHECK(zero.r >= 240);
    CHECK(zero.g >= 240);
    CHECK(zero.b >= 240);
    CHECK(r.image.at(r.layout.image_x, r.layout.image_y) ==
          io::colour_at(io::colormap::diverging_blue_red, 0.0));
    CHECK(io::auto_scale(640, 480) == 1);
    CHECK(io::auto_scale(4000, 3000) == 1);

    auto error_of = [](auto&& f) {
        try {
            f();
        } catch (const dtof::io_error& e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    const auto file = tmp / "bad.png";
    CHECK(error_of([&] {
              io::write_colormapped_png(file, v, 160, 119, io::colormap::viridis, 0, 1, "x");
          }).find("19200 values for a 160 x 119 image") != std::string::npos);
    CHECK(error_of([&] {
              io::write_colormapped_png(file, v, 160, 120, io::colormap::viridis, 1, 0, "x");
          }).find("bad.png: colour map: display range") != std::string::npos);
    CHECK(error_of([&] {
              io::write_colormapped_png(file, v, 160, 120, io::colormap::viridis, 0, INFINITY, "x");
          }).find("must be finite") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(file));
    // Equal limits are widened rather than refused.
    io::write_colormapped_png(file, v, 160, 120, io::colormap::viridis, 2.0, 2.0, "x", 1);
    CHECK(load_png(file).w > 160);
}

TEST_CASE("png: two translation units and the program's own stb_image_write coexist") {
    temp_dir tmp;
    CHECK(second_tu_write_map((tmp / "a.png").string()));
    const auto a = load_png(tmp / "a.png");
    CHECK(a.h >= 4);
    CHECK(second_tu_own_stb((tmp / "b.png").string()));
    const auto b = load_png(tmp / "b.png");
    CHECK(b.w == 2);
    CHECK(b.at(1, 0) == io::rgb8{0, 0, 255});
    const unsigned char grey[3] = {9, 9, 9};
    CHECK(stbi_write_png((tmp / "c.png").string().c_str(), 1, 1, 3, grey, 3) != 0);
    CHECK(load_png(tmp / "c.png").at(0, 0) == io::rgb8{9, 9, 9});
}
