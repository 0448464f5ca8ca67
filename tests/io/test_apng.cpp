// The animated PNG, checked byte by byte as a strict reader would: the
// signature, every chunk's CRC (zlib's crc32 over type and data), IHDR, acTL
// (frame count, loops), one fcTL per frame with the sequence numbers fcTL
// and fdAT share, delays from the frame rate, IDAT for the first frame and
// fdAT for the others, and every frame's data inflated (zlib's uncompress)
// to the pixels it was given. Then the velocity animation's frames: one
// range for all, padded to one size.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <zlib.h>

#include <dtof/io/animation.hpp>
#include <dtof/io/png.hpp>

#include "temp_dir.hpp"

namespace io = dtof::io;
using dtof_test::slurp;
using dtof_test::temp_dir;

namespace {

std::uint32_t be32(const std::string& s, std::size_t at) {
    const auto* p = reinterpret_cast<const unsigned char*>(s.data() + at);
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
           std::uint32_t{p[3]};
}

std::uint16_t be16(const std::string& s, std::size_t at) {
    const auto* p = reinterpret_cast<const unsigned char*>(s.data() + at);
    return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

struct chunk {
    std::string type, data;
};

/// Every chunk of a PNG file, each CRC checked.
std::vector<chunk> read_chunks(const std::string& file) {
    const std::string signature("\x89PNG\r\n\x1a\n", 8);
    REQUIRE(file.compare(0, 8, signature) == 0);
    std::vector<chunk> out;
    std::size_t at = 8;
    while (at < file.size()) {
        REQUIRE(at + 12 <= file.size());
        const std::uint32_t n = be32(file, at);
        REQUIRE(at + 12 + n <= file.size());
        const std::uint32_t crc = static_cast<std::uint32_t>(
            ::crc32(0L, reinterpret_cast<const Bytef*>(file.data() + at + 4), n + 4));
        CHECK(be32(file, at + 8 + n) == crc);
        out.push_back({file.substr(at + 4, 4), file.substr(at + 8, n)});
        at += 12 + n;
    }
    CHECK(at == file.size());
    return out;
}

/// A frame's zlib stream inflated and unfiltered (8-bit RGB, any filter None).
std::vector<std::uint8_t> inflate_rgb(const std::string& z, int w, int h) {
    const std::size_t stride = std::size_t(w) * 3 + 1;
    std::vector<std::uint8_t> raw(stride * h + 1);
    uLongf len = static_cast<uLongf>(raw.size());
    REQUIRE(::uncompress(raw.data(), &len, reinterpret_cast<const Bytef*>(z.data()),
                         static_cast<uLong>(z.size())) == Z_OK);
    REQUIRE(len == stride * h);
    std::vector<std::uint8_t> px;
    for (int y = 0; y < h; ++y) {
        REQUIRE(raw[y * stride] == 0); // filter None, which needs no neighbours to undo
        px.insert(px.end(), raw.begin() + static_cast<std::ptrdiff_t>(y * stride + 1),
                  raw.begin() + static_cast<std::ptrdiff_t>((y + 1) * stride));
    }
    return px;
}

io::rgb_image noise_image(int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    io::rgb_image img(w, h, {});
    for (auto& b : img.pixels)
        b = static_cast<std::uint8_t>(rng() & 0xff);
    return img;
}

} // namespace

TEST_CASE("APNG: the chunks, sequence numbers, frame count, delays and pixels of every frame") {
    const int w = 37, h = 23; // odd sizes: no row happens to align
    std::vector<io::rgb_image> frames;
    for (unsigned i = 0; i < 4; ++i)
        frames.push_back(noise_image(w, h, 11 + i));
    struct rate {
        double fps;
        std::uint16_t num, den;
    };
    for (const rate r : {rate{10.0, 1, 10}, rate{30.0, 1, 30}, rate{2.5, 2, 5},
                         rate{30000.0 / 1001.0, 1001, 30000}, rate{0.5, 2, 1}}) {
        CAPTURE(r.fps);
        const std::string file = io::encode_apng(frames, r.fps);
        const auto chunks = read_chunks(file);
        REQUIRE(chunks.size() >= 4);
        CHECK(chunks[0].type == "IHDR");
        REQUIRE(chunks[0].data.size() == 13);
        CHECK(be32(chunks[0].data, 0) == std::uint32_t(w));
        CHECK(be32(chunks[0].data, 4) == std::uint32_t(h));
        CHECK(chunks[0].data.substr(8) == std::string("\x08\x02\x00\x00\x00", 5));
        CHECK(chunks[1].type == "acTL"); // before any IDAT, as APNG requires
        REQUIRE(chunks[1].data.size() == 8);
        CHECK(be32(chunks[1].data, 0) == frames.size());
        CHECK(be32(chunks[1].data, 4) == 0); // loop for ever
        CHECK(chunks.back().type == "IEND");
        CHECK(chunks.back().data.empty());

        std::uint32_t next_sequence = 0;
        std::size_t frame = 0;
        std::string stream; // the current frame's zlib stream
        int fctl_count = 0;
        auto finish_frame = [&] {
            REQUIRE(frame < frames.size());
            CHECK(inflate_rgb(stream, w, h) == frames[frame].pixels);
            stream.clear();
            ++frame;
        };
        bool in_frame = false;
        for (std::size_t i = 2; i + 1 < chunks.size(); ++i) {
            const auto& c = chunks[i];
            if (c.type == "fcTL") {
                if (in_frame) finish_frame();
                in_frame = true;
                ++fctl_count;
                REQUIRE(c.data.size() == 26);
                CHECK(be32(c.data, 0) == next_sequence++);
                CHECK(be32(c.data, 4) == std::uint32_t(w));
                CHECK(be32(c.data, 8) == std::uint32_t(h));
                CHECK(be32(c.data, 12) == 0); // x offset
                CHECK(be32(c.data, 16) == 0); // y offset
                CHECK(be16(c.data, 20) == r.num);
                CHECK(be16(c.data, 22) == r.den);
                CHECK(static_cast<double>(r.num) / r.den ==
                      doctest::Approx(1.0 / r.fps).epsilon(1e-12));
                CHECK(c.data[24] == 0); // dispose: none
                CHECK(c.data[25] == 0); // blend: source
            } else if (c.type == "IDAT") {
                CHECK(frame == 0); // the default image is the first frame
                REQUIRE(in_frame);
                stream += c.data;
            } else if (c.type == "fdAT") {
                CHECK(frame > 0);
                REQUIRE(in_frame);
                REQUIRE(c.data.size() > 4);
                CHECK(be32(c.data, 0) == next_sequence++);
                stream += c.data.substr(4);
            } else {
                FAIL("unexpected chunk " << c.type);
            }
        }
        if (in_frame) finish_frame();
        CHECK(fctl_count == static_cast<int>(frames.size()));
        CHECK(frame == frames.size());
    }
}

TEST_CASE("APNG: refused inputs, and the file written whole") {
    std::vector<io::rgb_image> frames{noise_image(8, 6, 1), noise_image(8, 5, 2)};
    CHECK_THROWS_WITH_AS(io::encode_apng(frames, 10.0),
                         doctest::Contains("frame 1 is 8 x 5, frame 0 8 x 6"), dtof::io_error);
    frames.pop_back();
    CHECK_THROWS_AS(io::encode_apng(frames, 0.0), dtof::io_error);
    CHECK_THROWS_AS(io::encode_apng(frames, std::numeric_limits<double>::infinity()),
                    dtof::io_error);
    CHECK_THROWS_AS(io::encode_apng(std::span<const io::rgb_image>{}, 10.0), dtof::io_error);
    temp_dir tmp;
    io::write_apng(tmp / "a.png", frames, 10.0);
    CHECK(slurp(tmp / "a.png") == io::encode_apng(frames, 10.0));
}

TEST_CASE("the velocity animation: one colour range for every frame, one size for all") {
    const int w = 6, h = 4;
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    // frame 0 spans +-1 m/s, frame 1 +-3 m/s and has an invalid pixel
    std::vector<float> a(w * h), b(w * h);
    for (int i = 0; i < w * h; ++i) {
        a[std::size_t(i)] = -1.0f + 2.0f * static_cast<float>(i) / (w * h - 1);
        b[std::size_t(i)] = 3.0f * a[std::size_t(i)];
    }
    b[5] = nan;
    const std::vector<std::span<const float>> maps{a, b};
    const auto range = io::common_range(maps, io::range_kind::symmetric, 0.0);
    CHECK(range.lo == doctest::Approx(-3.0));
    CHECK(range.hi == doctest::Approx(3.0));
    const io::map_style style{io::colormap::diverging_blue_red, range, "velocity [m/s]", 4};
    const auto frames = io::render_map_frames(maps, w, h, style);
    REQUIRE(frames.size() == 2);
    CHECK(frames[0].width == frames[1].width);
    CHECK(frames[0].height == frames[1].height);
    // a value has one colour in every frame: frame 0's 1 m/s (its last pixel)
    // is two thirds up the common range, not the top of a range of its own
    const auto lay = io::render_map(a, w, h, style).layout;
    auto colour = [&](const io::rgb_image& img, int x, int y) {
        return img.at(lay.image_x + x * lay.scale + 1, lay.image_y + y * lay.scale + 1);
    };
    const dtof::io::rgb8 want = io::colour_at(style.map, (1.0 - range.lo) / (range.hi - range.lo));
    CHECK(colour(frames[0], w - 1, h - 1) == want);
    CHECK_FALSE(colour(frames[0], w - 1, h - 1) == io::colour_at(style.map, 1.0));
    CHECK(colour(frames[1], w - 1, h - 1) == io::colour_at(style.map, 1.0));
    CHECK(colour(frames[0], 0, 0) == io::colour_at(style.map, (-1.0 - range.lo) / 6.0));
    CHECK(colour(frames[1], 5, 0) == io::nan_colour);
}
