#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <dtof/layout/layout.hpp>

using namespace dtof;

namespace {

subframe sub(int plane, pixel_set pixels = pixel_set::all, int sensor = 0) {
    subframe s;
    s.sensor_frequency_hz = 30e6;
    s.plane = plane;
    s.pixels = pixels;
    s.sensor = sensor;
    return s;
}

capture_meta meta_of(int w, int h, std::string layout, std::vector<subframe> subs) {
    capture_meta m;
    m.width = w;
    m.height = h;
    m.exposure_s = 1.5e-3;
    m.illumination_hz = 30e6;
    m.layout = std::move(layout);
    m.subframes = std::move(subs);
    return m;
}

raw_planes raw_of(int planes, int w, int h, const std::function<float(int, int, int)>& f) {
    raw_planes r{planes, h, w, std::vector<float>(static_cast<std::size_t>(planes) * w * h)};
    for (int p = 0; p < planes; ++p)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                r.plane(p)[y * w + x] = f(p, x, y);
    return r;
}

struct demuxed {
    image_buffer<float> value;
    image_buffer<std::uint8_t> valid;
};

template <class L>
demuxed demux(const L& layout, const capture_meta& m, const raw_planes& raw, int subframe) {
    demuxed d{image_buffer<float>(m.width, m.height, -1.0f),
              image_buffer<std::uint8_t>(m.width, m.height, 7)};
    layout.demultiplex(m, raw, subframe, d.value.view(), d.valid.view());
    return d;
}

template <class F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const layout_error& e) {
        return e.what();
    }
    return "no error";
}

bool has(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

} // namespace

// ---- sequential ----------------------------------------------------------------------------

TEST_CASE("sequential: identity per plane, non-finite samples invalid") {
    const auto m = meta_of(5, 4, "sequential", {sub(0), sub(2), sub(1)});
    auto raw = raw_of(3, 5, 4, [](int p, int x, int y) { return 100.0f * p + 10.0f * y + x; });
    raw.plane(2)[1 * 5 + 3] = std::nanf("");
    const sequential L;
    const auto d = demux(L, m, raw, 1); // subframe 1 reads plane 2
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x) {
            if (x == 3 && y == 1) {
                CHECK(d.valid(x, y) == 0);
                CHECK(std::isnan(d.value(x, y)));
            } else {
                CHECK(d.valid(x, y) == 1);
                CHECK(d.value(x, y) == 200.0f + 10.0f * y + x);
            }
        }
    CHECK(L.subframe_at(m, 2, 0, 0) == 1);
    CHECK(L.subframe_at(m, 1, 4, 3) == 2);
    CHECK(L.subframe_at(m, 3, 0, 0) == -1);
    CHECK(L.scene_position(m, 0, 3, 2) == std::array<double, 2>{3.0, 2.0});
}

TEST_CASE("sequential: validate rejects captures that do not fit") {
    const sequential L;
    CHECK(has(error_of([&] {
                  L.validate(meta_of(4, 4, "sequential", {sub(0), sub(3)}), 3);
              }),
              "subframe 1 reads \"plane\": 3 but the raw data has 3 planes"));
    CHECK(has(error_of([&] {
                  L.validate(meta_of(4, 4, "sequential", {sub(1), sub(1)}), 3);
              }),
              "subframes 0 and 1 both claim all samples of plane 1"));
    CHECK(has(
        error_of([&] { L.validate(meta_of(4, 4, "sequential", {sub(0, pixel_set::even)}), 1); }),
        "\"pixels\": \"even\""));
    CHECK(has(
        error_of([&] { L.validate(meta_of(4, 4, "sequential", {sub(0, pixel_set::all, 1)}), 1); }),
        "only the dual_sensor layout has a sensor 1"));
    CHECK(
        has(error_of([&] { L.validate(meta_of(0, 4, "sequential", {sub(0)}), 1); }), "\"width\""));
    CHECK(has(error_of([&] { L.validate(meta_of(4, 4, "sequential", {}), 1); }), "no subframes"));
    // raw planes of the wrong size are caught before any pixel is read
    const auto m = meta_of(4, 4, "sequential", {sub(0)});
    const auto small = raw_of(1, 4, 3, [](int, int, int) { return 1.0f; });
    image_buffer<float> out(4, 4);
    image_buffer<std::uint8_t> valid(4, 4);
    CHECK(has(error_of([&] { L.demultiplex(m, small, 0, out.view(), valid.view()); }),
              "raw planes are 4 x 3 but meta.json says 4 x 4"));
    image_buffer<float> wrong(3, 4);
    CHECK_THROWS_AS(L.demultiplex(m, raw_of(1, 4, 4, [](int, int, int) { return 1.0f; }), 0,
                                  wrong.view(), valid.view()),
                    domain_error);
    CHECK(has(error_of([&] {
                  L.demultiplex(m, raw_of(1, 4, 4, [](int, int, int) { return 1.0f; }), 2,
                                out.view(), valid.view());
              }),
              "subframe index 2"));
}

// ---- checkerboard --------------------------------------------------------------------------

namespace {
const auto checker_meta = [](int w, int h) {
    return meta_of(w, h, "checkerboard", {sub(0, pixel_set::even), sub(0, pixel_set::odd)});
};
} // namespace

TEST_CASE("checkerboard: carried samples pass through, a linear field is reproduced exactly") {
    const int w = 9, h = 7;
    const auto m = checker_meta(w, h);
    // even pixels carry f = 1000 + 20 x - 13 y, odd pixels carry the guide g = 400 - 5 x + 9 y
    auto f = [](int x, int y) { return 1000.0 + 20.0 * x - 13.0 * y; };
    auto g = [](int x, int y) { return 400.0 - 5.0 * x + 9.0 * y; };
    const auto raw = raw_of(1, w, h, [&](int, int x, int y) {
        return static_cast<float>((x + y) % 2 == 0 ? f(x, y) : g(x, y));
    });
    const checkerboard L;
    const auto even = demux(L, m, raw, 0);
    const auto odd = demux(L, m, raw, 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            REQUIRE(even.valid(x, y) == 1);
            REQUIRE(odd.valid(x, y) == 1);
            // inside, opposite neighbours get equal weights on a linear guide: exact
            const bool interior = x > 0 && y > 0 && x < w - 1 && y < h - 1;
            if ((x + y) % 2 == 0 || interior)
                CHECK(even.value(x, y) == doctest::Approx(f(x, y)).epsilon(1e-6));
            if ((x + y) % 2 == 1 || interior)
                CHECK(odd.value(x, y) == doctest::Approx(g(x, y)).epsilon(1e-6));
        }
    CHECK(L.subframe_at(m, 0, 2, 2) == 0);
    CHECK(L.subframe_at(m, 0, 2, 1) == 1);
    CHECK(L.subframe_at(m, 1, 2, 1) == -1);
}

TEST_CASE("checkerboard: a smooth field interpolates within a small error") {
    const int w = 32, h = 24;
    const auto m = checker_meta(w, h);
    auto f = [](int x, int y) { return 2000.0 + 800.0 * std::sin(0.15 * x) * std::cos(0.11 * y); };
    auto g = [](int x, int y) { return 900.0 + 300.0 * std::cos(0.1 * x + 0.07 * y); };
    const auto raw = raw_of(1, w, h, [&](int, int x, int y) {
        return static_cast<float>((x + y) % 2 == 0 ? f(x, y) : g(x, y));
    });
    const auto even = demux(checkerboard{}, m, raw, 0);
    // Bilinear-type interpolation error of a 4-neighbour mean: |f_xx + f_yy| / 4 * h^2,
    // here at most 800 (0.15^2 + 0.11^2) / 4 = 6.9 electrons out of 2000.
    double worst = 0.0;
    for (int y = 1; y < h - 1; ++y)
        for (int x = 1; x < w - 1; ++x)
            if ((x + y) % 2 == 1) worst = std::max(worst, std::fabs(even.value(x, y) - f(x, y)));
    CHECK(worst < 7.0);
    CHECK(worst > 0.0); // it is an interpolation, not a copy
}

TEST_CASE("checkerboard: the guide keeps a step edge sharp") {
    const int w = 16, h = 8;
    const auto m = checker_meta(w, h);
    // a step at x = 8 in both subframes: f 100 | 1000, guide 50 | 500
    const auto raw = raw_of(1, w, h, [&](int, int x, int y) {
        const bool left = x < 8;
        return (x + y) % 2 == 0 ? (left ? 100.0f : 1000.0f) : (left ? 50.0f : 500.0f);
    });
    const auto even = demux(checkerboard{}, m, raw, 0);
    for (int y = 1; y < h - 1; ++y) {
        // the missing even samples beside the edge: x = 7 (left) and x = 8 (right)
        const int xl = (7 + y) % 2 == 1 ? 7 : 6;
        const int xr = (8 + y) % 2 == 1 ? 8 : 9;
        INFO("y = " << y);
        // An unguided 4-neighbour mean would give 325 at x = 7 and 775 at x = 8.
        if (xl == 7) CHECK(even.value(xl, y) == doctest::Approx(100.0).epsilon(0.01));
        if (xr == 8) CHECK(even.value(xr, y) == doctest::Approx(1000.0).epsilon(0.01));
    }
}

namespace {
/// The guided interpolation of checkerboard.hpp pixel by pixel, every neighbour tested for
/// being inside the frame and finite: what every pixel got before rows of finite samples
/// took a path without the tests. Returns the value, valid and noise scale at (x, y).
struct interpolated {
    float value;
    bool valid;
    float scale;
};
interpolated guided_at(image_view<const float> in, int parity, int x, int y, double threshold) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const int w = in.width, h = in.height;
    auto finite_at = [&](int qx, int qy) {
        return qx >= 0 && qy >= 0 && qx < w && qy < h && std::isfinite(in(qx, qy));
    };
    if ((x + y) % 2 == parity) {
        const bool ok = std::isfinite(in(x, y));
        return {ok ? in(x, y) : nan, ok, ok ? 1.0f : nan};
    }
    static constexpr int dx[4] = {-1, 1, 0, 0};
    static constexpr int dy[4] = {0, 0, -1, 1};
    const bool guided = std::isfinite(in(x, y));
    const double g = guided ? in(x, y) : 0.0;
    double value[4] = {}, diff[4] = {}, mag = std::fabs(g);
    bool use[4] = {};
    int n = 0, n_guide = guided ? 1 : 0;
    for (int k = 0; k < 4; ++k) {
        const int qx = x + dx[k], qy = y + dy[k];
        use[k] = finite_at(qx, qy);
        if (!use[k]) continue;
        ++n;
        value[k] = in(qx, qy);
        double pair_sum = 0.0, any_sum = 0.0;
        int pairs = 0, count = 0;
        for (int i = 0; i < 4; i += 2) {
            const bool a = finite_at(qx + dx[i], qy + dy[i]);
            const bool b = finite_at(qx + dx[i + 1], qy + dy[i + 1]);
            const double va = a ? in(qx + dx[i], qy + dy[i]) : 0.0;
            const double vb = b ? in(qx + dx[i + 1], qy + dy[i + 1]) : 0.0;
            if (a && b) {
                pair_sum += 0.5 * (va + vb);
                ++pairs;
            }
            any_sum += va + vb;
            count += int(a) + int(b);
        }
        const double g_q = pairs > 0 ? pair_sum / pairs : (count > 0 ? any_sum / count : g);
        diff[k] = guided ? g - g_q : 0.0;
        if (count > 0) {
            mag += std::fabs(g_q);
            ++n_guide;
        }
    }
    if (n == 0) return {nan, false, nan};
    const double scale = threshold * (n_guide > 0 ? mag / n_guide : 0.0) + 1e-30;
    double wsum = 0, vsum = 0, plain = 0, w2sum = 0;
    for (int k = 0; k < 4; ++k) {
        if (!use[k]) continue;
        const double t = diff[k] / scale;
        const double wk = 1.0 / (1.0 + t * t);
        wsum += wk;
        w2sum += wk * wk;
        vsum += wk * value[k];
        plain += value[k];
    }
    return {static_cast<float>(wsum > 0.0 ? vsum / wsum : plain / n), true,
            static_cast<float>(wsum > 0.0 ? w2sum / (wsum * wsum) : 1.0 / n)};
}
} // namespace

TEST_CASE("checkerboard: every pixel as the per-pixel algorithm with all its tests gives it") {
    // a textured field with steps, noise and a few non-finite samples (a NaN, an inf and a
    // border NaN), so that rows with and without them, borders and interiors all occur
    const int w = 37, h = 23;
    const auto m = checker_meta(w, h);
    std::uint32_t state = 12345;
    auto noise = [&] {
        state = state * 1664525u + 1013904223u;
        return static_cast<double>(state >> 8) / double(1 << 24) - 0.5;
    };
    auto raw = raw_of(1, w, h, [&](int, int x, int y) {
        const double base = (x / 7 + y / 5) % 2 ? 1500.0 : 300.0;
        return static_cast<float>(base + 40.0 * std::sin(0.7 * x) + 25.0 * noise());
    });
    raw.plane(0)[5 * w + 11] = std::numeric_limits<float>::quiet_NaN();
    raw.plane(0)[14 * w + 20] = std::numeric_limits<float>::infinity();
    raw.plane(0)[0 * w + 30] = std::numeric_limits<float>::quiet_NaN();
    const image_view<const float> plane = static_cast<const raw_planes&>(raw).view(0);
    for (double threshold : {0.05, 0.3}) {
        const checkerboard L{.edge_threshold = threshold};
        for (int j = 0; j < 2; ++j) {
            CAPTURE(threshold);
            CAPTURE(j);
            image_buffer<float> value(w, h, -1.0f), scale(w, h, -1.0f);
            image_buffer<std::uint8_t> valid(w, h, 7);
            L.demultiplex(m, raw, j, value.view(), valid.view(), scale.view());
            std::size_t differ = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const auto e = guided_at(plane, j, x, y, threshold);
                    const bool same =
                        valid(x, y) == (e.valid ? 1 : 0) &&
                        (e.valid ? value(x, y) == e.value && scale(x, y) == e.scale
                                 : std::isnan(value(x, y)) && std::isnan(scale(x, y)));
                    if (!same) ++differ;
                }
            CHECK(differ == 0);
        }
    }
}

TEST_CASE("checkerboard: half resolution copies raw samples within 2-pixel cells") {
    const int w = 5, h = 2;
    const auto m = checker_meta(w, h);
    const auto raw = raw_of(1, w, h, [](int, int x, int y) { return 10.0f * y + x; });
    const checkerboard L{.mode = checkerboard_mode::half_resolution};
    const auto even = demux(L, m, raw, 0);
    const auto odd = demux(L, m, raw, 1);
    // Row 0: even samples at x = 0, 2, 4; odd at 1, 3. Row 1: even at 1, 3; odd at 0, 2, 4.
    const float nan = std::nanf("");
    const float even_expected[2][5] = {{0, 0, 2, 2, 4}, {11, 11, 13, 13, nan}};
    const float odd_expected[2][5] = {{1, 1, 3, 3, nan}, {10, 10, 12, 12, 14}};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            INFO("x = " << x << ", y = " << y);
            if (std::isnan(even_expected[y][x])) {
                CHECK(even.valid(x, y) == 0);
                CHECK(std::isnan(even.value(x, y)));
            } else {
                CHECK(even.valid(x, y) == 1);
                CHECK(even.value(x, y) == even_expected[y][x]);
            }
            if (std::isnan(odd_expected[y][x])) {
                CHECK(odd.valid(x, y) == 0);
            } else {
                CHECK(odd.valid(x, y) == 1);
                CHECK(odd.value(x, y) == odd_expected[y][x]);
            }
        }
}

TEST_CASE("checkerboard: validate rejects captures that do not fit") {
    const checkerboard L;
    CHECK(has(error_of([&] {
                  L.validate(meta_of(4, 4, "checkerboard",
                                     {sub(0, pixel_set::even), sub(0, pixel_set::all)}),
                             1);
              }),
              "subframe 1 has no \"pixels\": \"even\" or \"odd\""));
    CHECK(has(error_of([&] {
                  L.validate(meta_of(4, 4, "checkerboard",
                                     {sub(0, pixel_set::odd), sub(0, pixel_set::odd)}),
                             1);
              }),
              "subframes 0 and 1 both claim the odd pixels of plane 0"));
    CHECK(has(error_of([&] {
                  L.validate(meta_of(4, 4, "checkerboard",
                                     {sub(0, pixel_set::even), sub(1, pixel_set::odd)}),
                             1);
              }),
              "reads \"plane\": 1 but the raw data has 1 planes"));
    CHECK(has(error_of([&] {
                  L.validate(meta_of(4, 4, "checkerboard", {sub(0, pixel_set::even, 1)}), 1);
              }),
              "sensor"));
    CHECK(
        has(error_of([&] { checkerboard{.edge_threshold = 0.0}.validate(checker_meta(4, 4), 1); }),
            "edge_threshold"));
    CHECK_NOTHROW(L.validate(checker_meta(4, 4), 1));
}

// ---- dual sensor ---------------------------------------------------------------------------

namespace {
capture_meta dual_meta(int w, int h, std::optional<affine2> reg) {
    auto m = meta_of(w, h, "dual_sensor", {sub(0, pixel_set::all, 0), sub(1, pixel_set::all, 1)});
    m.registration = reg;
    return m;
}
} // namespace

TEST_CASE("dual_sensor: identity registration copies the sensor-1 plane") {
    const auto m = dual_meta(6, 5, affine2{});
    const auto raw =
        raw_of(2, 6, 5, [](int p, int x, int y) { return 1000.0f * p + 7.0f * x - 3.0f * y; });
    const dual_sensor L;
    const auto s1 = demux(L, m, raw, 1);
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 6; ++x) {
            CHECK(s1.valid(x, y) == 1);
            CHECK(s1.value(x, y) == 1000.0f + 7.0f * x - 3.0f * y);
        }
    const auto s0 = demux(L, m, raw, 0);
    CHECK(s0.value(4, 2) == 28.0f - 6.0f);
}

TEST_CASE("dual_sensor: a sub-pixel shift reproduces a linear ramp exactly, outside is invalid") {
    const int w = 10, h = 8;
    // sensor-1 pixel (u, v) sees sensor-0 pixel (u + 0.3, v - 0.6)
    const affine2 reg{{1.0, 0.0, 0.3, 0.0, 1.0, -0.6}};
    const auto m = dual_meta(w, h, reg);
    auto ramp = [](double u, double v) { return 5.0 + 2.0 * u + 3.0 * v; };
    const auto raw =
        raw_of(2, w, h, [&](int, int x, int y) { return static_cast<float>(ramp(x, y)); });
    const dual_sensor L;
    const auto d = demux(L, m, raw, 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // preimage (x - 0.3, y + 0.6): inside when 0.3 <= x <= w - 0.7 and y <= h - 1.6
            const bool inside = x >= 1 && y <= h - 2;
            INFO("x = " << x << ", y = " << y);
            REQUIRE(d.valid(x, y) == (inside ? 1 : 0));
            if (inside)
                CHECK(d.value(x, y) == doctest::Approx(ramp(x - 0.3, y + 0.6)).epsilon(1e-6));
            else
                CHECK(std::isnan(d.value(x, y)));
        }
    const auto p = L.scene_position(m, 1, 2, 3);
    CHECK(p[0] == doctest::Approx(2.3));
    CHECK(p[1] == doctest::Approx(2.4));
    CHECK(L.scene_position(m, 0, 2, 3) == std::array<double, 2>{2.0, 3.0});
}

TEST_CASE("dual_sensor: a rotated, scaled registration inverts correctly") {
    const int w = 20, h = 20;
    const double c = std::cos(0.1) * 1.05, s = std::sin(0.1) * 1.05;
    const affine2 reg{{c, -s, 1.5, s, c, -0.5}};
    const auto m = dual_meta(w, h, reg);
    auto ramp = [](double u, double v) { return 100.0 - 4.0 * u + 1.5 * v; };
    const auto raw =
        raw_of(2, w, h, [&](int, int x, int y) { return static_cast<float>(ramp(x, y)); });
    const auto d = demux(dual_sensor{}, m, raw, 1);
    const affine2 inv = inverse(reg);
    int checked = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const auto uv = inv.apply(x, y);
            // the preimage maps forward onto (x, y)
            const auto back = reg.apply(uv[0], uv[1]);
            CHECK(back[0] == doctest::Approx(x));
            CHECK(back[1] == doctest::Approx(y));
            if (d.valid(x, y)) {
                CHECK(d.value(x, y) == doctest::Approx(ramp(uv[0], uv[1])).epsilon(1e-5));
                ++checked;
            } else {
                CHECK((uv[0] < 0 || uv[1] < 0 || uv[0] > w - 1 || uv[1] > h - 1));
            }
        }
    CHECK(checked > 250);
}

TEST_CASE("dual_sensor: every pixel is sample_bilinear at the inverse registration") {
    // rotated and scaled onto a noisy field with non-finite samples; the noise scale is the
    // bilinear weights' sum of squares
    const int w = 41, h = 29;
    const double c = std::cos(0.2) * 0.97, s = std::sin(0.2) * 0.97;
    const affine2 reg{{c, -s, 2.25, s, c, -1.5}};
    const auto m = dual_meta(w, h, reg);
    std::uint32_t state = 99;
    auto raw = raw_of(2, w, h, [&](int, int x, int y) {
        state = state * 1664525u + 1013904223u;
        return static_cast<float>(500.0 + 30.0 * x - 7.0 * y + double(state >> 20));
    });
    raw.plane(1)[7 * w + 13] = std::numeric_limits<float>::quiet_NaN();
    raw.plane(1)[20 * w + 30] = -std::numeric_limits<float>::infinity();
    image_buffer<float> value(w, h, -1.0f), scale(w, h, -1.0f);
    image_buffer<std::uint8_t> valid(w, h, 7);
    dual_sensor{}.demultiplex(m, raw, 1, value.view(), valid.view(), scale.view());
    const affine2 inv = inverse(reg);
    const image_view<const float> plane = static_cast<const raw_planes&>(raw).view(1);
    std::size_t differ = 0, inside = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const auto [u, v] = inv.apply(x, y);
            const float e = sample_bilinear(plane, u, v, sample_border::centres);
            const bool ok = std::isfinite(e);
            inside += ok ? 1 : 0;
            const double fx = u - std::floor(u), fy = v - std::floor(v);
            const auto e_scale = static_cast<float>(((1 - fx) * (1 - fx) + fx * fx) *
                                                    ((1 - fy) * (1 - fy) + fy * fy));
            const bool same = valid(x, y) == (ok ? 1 : 0) &&
                              (ok ? value(x, y) == e && scale(x, y) == e_scale
                                  : std::isnan(value(x, y)) && std::isnan(scale(x, y)));
            if (!same) ++differ;
        }
    CHECK(inside > std::size_t(w) * h / 2);
    CHECK(inside < std::size_t(w) * h);
    CHECK(differ == 0);
}

TEST_CASE("dual_sensor: validate rejects captures that do not fit") {
    const dual_sensor L;
    CHECK(has(error_of([&] { L.validate(dual_meta(4, 4, std::nullopt), 2); }),
              "no \"registration\""));
    CHECK(has(error_of([&] {
                  L.validate(dual_meta(4, 4, affine2{{1, 2, 0, 2, 4, 0}}), 2);
              }),
              "singular"));
    CHECK(has(error_of([&] { L.validate(dual_meta(4, 4, affine2{}), 1); }), "\"plane\": 1"));
    auto bad_pixels = dual_meta(4, 4, affine2{});
    bad_pixels.subframes[1].pixels = pixel_set::odd;
    CHECK(has(error_of([&] { L.validate(bad_pixels, 2); }), "\"pixels\": \"odd\""));
    auto bad_sensor = dual_meta(4, 4, affine2{});
    bad_sensor.subframes[1].sensor = 2;
    CHECK(has(error_of([&] { L.validate(bad_sensor, 2); }), "\"sensor\": 2; expected 0 or 1"));
    CHECK_NOTHROW(L.validate(dual_meta(4, 4, affine2{}), 2));
}

// ---- run-time selection ----------------------------------------------------------------------

namespace {
/// Everything on plane 0 belongs to subframe 0, and a demultiplexed image is the plane times 2.
struct doubling {
    static constexpr std::string_view name = "doubling";
    int subframe_at(const capture_meta&, int plane, int, int) const { return plane == 0 ? 0 : -1; }
    std::array<double, 2> scene_position(const capture_meta&, int, int x, int y) const {
        return {double(x), double(y)};
    }
    void validate(const capture_meta& m, int planes) const {
        if (planes < 1 || m.subframes.size() != 1)
            throw layout_error("doubling: one subframe on plane 0");
    }
    void demultiplex(const capture_meta& m, const raw_planes& raw, int, image_view<float> out,
                     image_view<std::uint8_t> valid) const {
        for (int y = 0; y < m.height; ++y)
            for (int x = 0; x < m.width; ++x) {
                out(x, y) = 2.0f * raw.plane(0)[y * m.width + x];
                valid(x, y) = 1;
            }
    }
};
static_assert(sensor_layout<doubling>);
} // namespace

TEST_CASE("registry: built-ins by name, unknown names listed, user layouts registered") {
    auto& g = layout_registry::global();
    CHECK(g.contains("sequential"));
    CHECK(g.contains("checkerboard"));
    CHECK(g.contains("dual_sensor"));
    CHECK(g.make("checkerboard").name() == "checkerboard");
    CHECK(g.make("checkerboard").target<checkerboard>() != nullptr);
    CHECK(g.make("checkerboard").target<sequential>() == nullptr);
    const auto e = error_of([&] { (void)g.make("interleaved"); });
    CHECK(has(e, "unknown sensor layout \"interleaved\""));
    CHECK(has(e, "\"checkerboard\", \"dual_sensor\", \"sequential\""));

    layout_registry local;
    local.add<doubling>();
    CHECK(has(error_of([&] { local.add<doubling>(); }), "already registered"));
    CHECK_NOTHROW(local.add<doubling>({}, true));
    const any_layout L = local.make("doubling");
    const auto m = meta_of(3, 2, "doubling", {sub(0)});
    const auto raw = raw_of(1, 3, 2, [](int, int x, int y) { return float(x + 3 * y); });
    const auto d = demultiplex_all(L, m, raw);
    REQUIRE(d.subframes.size() == 1);
    CHECK(d.subframes[0](2, 1) == 10.0f);
    CHECK(d.valid(2, 1) == 1);
    CHECK(L.subframe_at(m, 0, 1, 1) == 0);
}

TEST_CASE("layout_of + demultiplex_all: one mask for every subframe") {
    auto m =
        dual_meta(6, 4, affine2{{1.0, 0.0, 1.0, 0.0, 1.0, 0.0}}); // sensor 1 shifted by one column
    m.layout = "dual_sensor";
    const auto raw = raw_of(2, 6, 4, [](int p, int x, int) { return float(p * 100 + x); });
    const auto d = demultiplex_all(layout_of(m), m, raw);
    REQUIRE(d.subframes.size() == 2);
    for (int y = 0; y < 4; ++y) {
        CHECK(d.valid(0, y) == 0); // preimage x = -1
        for (int x = 1; x < 6; ++x) {
            CHECK(d.valid(x, y) == 1);
            CHECK(d.subframes[1](x, y) == float(100 + x - 1));
        }
    }
    auto bad = m;
    bad.layout = "nonexistent";
    CHECK_THROWS_AS((void)layout_of(bad), layout_error);
}
