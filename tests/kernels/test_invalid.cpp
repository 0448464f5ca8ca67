// Invalid pixels (hand-made, with hand-written expected reasons), the row
// pool's bit-identical results, and bad calls rejected before any pixel.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "support.hpp"

using namespace kt;

namespace {

/// A one-row frame of the given pixels, each given as (h0, h90, m0, m90) electrons.
struct pix {
    float h0, h90, m0, m90;
};

template <class S = float>
inputs<S> row_of(kernel k, const std::vector<pix>& px) {
    inputs<S> in;
    const int w = static_cast<int>(px.size());
    for (int i = 0; i < input_count(k); ++i)
        in.p.emplace_back(w, 1, 0, S(0));
    for (int x = 0; x < w; ++x) {
        const pix& p = px[std::size_t(x)];
        const float role[4] = {p.h0, p.h90, p.m0, p.m90};
        std::vector<float> v;
        for (int i = 0; i < input_count(k); ++i)
            v.push_back(role[input_role(k, i)]);
        for (int i = 0; i < input_count(k); ++i)
            in.p[std::size_t(i)].at(x, 0) = static_cast<S>(v[std::size_t(i)]);
    }
    return in;
}

template <class F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const dtof::domain_error& e) {
        return e.what();
    }
    return "no error";
}
bool has(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

} // namespace

TEST_CASE("invalid pixels: each reason, NaN outputs, and valid neighbours untouched") {
    const float nan = std::nanf("");
    const float inf = INFINITY;
    pixel_options opt;
    opt.min_magnitude_e = 50.0f;
    opt.max_speed_mps = 100.0f;
    // r = 0.02 -> v = 3331 * 0.02 / (0.02 - 1) = -68 m/s (valid, |v| < 100);
    // r = 0.05 -> |v| = 175 m/s (> max); r = 1.5 is beyond the pole.
    const std::vector<pix> px = {
        {20, 10, 1000, 500},    // 0 valid
        {20, 10, 0, 0},         // 1 no signal
        {0.4f, 0.2f, 20, 10},   // 2 r = 0.02 but |m| = 20, |M| = 22 < 50
        {50, 25, 1000, 500},    // 3 r = 0.05: |v| = 175 > 100
        {1500, 750, 1000, 500}, // 4 r = 1.5
        {nan, 10, 1000, 500},   // 5 not finite (h0)
        {20, 10, inf, 500},     // 6 not finite (m0)
        {20, 10, 1000, 500},    // 7 valid, but flagged by the mask
        {20, 10, 0, 500},       // 8 m0 = 0 with m90 != 0
    };
    std::uint8_t mask[9] = {0, 0, 0, 0, 0, 0, 0, 1, 0};
    opt.saturation_mask = image_view<const std::uint8_t>(mask, 9, 1);
    using namespace dtof::kernels::reason;
    // Expected reasons by kernel, written out by hand.
    struct expectation {
        kernel k;
        std::uint8_t r[9];
    };
    const expectation table[] = {
        {kernel::ratio,
         {none, zero_signal, low_amplitude, out_of_range, out_of_range, not_finite, not_finite,
          saturated, zero_signal}},
        // phase ignores h and speed; m0 = 0 alone is a valid phase
        {kernel::phase,
         {none, zero_signal, low_amplitude, none, none, none, not_finite, saturated, none}},
        {kernel::quadrature,
         {none, zero_signal, low_amplitude, out_of_range, out_of_range, not_finite, not_finite,
          saturated, none}},
        {kernel::corrected3,
         {none, zero_signal, low_amplitude, out_of_range, out_of_range, not_finite, not_finite,
          saturated, zero_signal}},
        {kernel::corrected4,
         {none, zero_signal, low_amplitude, out_of_range, out_of_range, not_finite, not_finite,
          saturated, none}},
    };
    for (const auto& e : table) {
        const auto in = row_of(e.k, px);
        for (const auto& how : all_runners()) {
            INFO(std::string(kernel_name(e.k)) << ", " << how.name());
            outputs out(e.k, 9, 1, 0);
            run(how, e.k, plan_constants::of(test_plan), in, out, opt, 0.0);
            for (int x = 0; x < 9; ++x) {
                INFO("pixel " << x << ": " << describe_reason(out.reason.at(x, 0)));
                CHECK(out.reason.at(x, 0) == e.r[x]);
                for (const auto& o : out.o)
                    CHECK(std::isnan(o.at(x, 0)) == (e.r[x] != none));
            }
            // pixel 0 by hand: r = 0.02, v = D c / (2 w_g) r / (r - 1)
            const double expected_v = plan_constants::of(test_plan).beat_rad_s *
                                      plan_constants::of(test_plan).metres_per_rad * 0.02 /
                                      (0.02 - 1.0);
            if (e.k != kernel::phase)
                CHECK(out.o[0].at(0, 0) == doctest::Approx(expected_v).epsilon(1e-6));
        }
    }
}

TEST_CASE("float samples at the edges of the kernels' float domain") {
    // Below 1e-15 a tested magnitude is no signal (denormal squares, undefined
    // reciprocal estimates); a sample beyond 1e18 is not finite for the kernels
    // (products of two samples overflow float). Both are flagged, never computed.
    const std::vector<pix> px = {
        {20, 10, 1000, 500},              // 0 valid, r = 0.02
        {-1, 0, 1e-40f, 0},               // 1 a denormal homodyne sample
        {1e-20f, 0, 1e-16f, 1e-16f},      // 2 magnitudes below 1e-15
        {1e38f, 0, -1e38f, 0},            // 3 far beyond 1e18
        {20, 10, 1000, 2e18f},            // 4 m90 beyond 1e18
        {1.8e16f, 9e15f, 9e17f, 4.5e17f}, // 5 large but inside: r = 0.02
    };
    using namespace dtof::kernels::reason;
    struct expectation {
        kernel k;
        std::uint8_t r[6];
    };
    const expectation table[] = {
        {kernel::ratio, {none, zero_signal, zero_signal, not_finite, none, none}},
        {kernel::phase, {none, zero_signal, zero_signal, not_finite, not_finite, none}},
        {kernel::quadrature, {none, zero_signal, zero_signal, not_finite, not_finite, none}},
        {kernel::corrected3, {none, zero_signal, zero_signal, not_finite, not_finite, none}},
        {kernel::corrected4, {none, zero_signal, zero_signal, not_finite, not_finite, none}},
    };
    const pixel_options opt;
    const auto pc = plan_constants::of(test_plan);
    const double expected_v = pc.beat_rad_s * pc.metres_per_rad * 0.02 / (0.02 - 1.0);
    for (const auto& e : table) {
        const auto in = row_of(e.k, px);
        for (int x = 0; x < 6; ++x) {
            INFO(kernel_name(e.k) << " reference, pixel " << x);
            CHECK(expected(test_plan, e.k, in, x, 0, opt, 0.0).reason == e.r[x]);
        }
        for (const auto& how : all_runners()) {
            INFO(std::string(kernel_name(e.k)) << ", " << how.name());
            outputs out(e.k, 6, 1, 0);
            run(how, e.k, pc, in, out, opt, 0.0);
            for (int x = 0; x < 6; ++x) {
                INFO("pixel " << x << ": " << describe_reason(out.reason.at(x, 0)));
                CHECK(out.reason.at(x, 0) == e.r[x]);
                for (const auto& o : out.o)
                    CHECK(std::isnan(o.at(x, 0)) == (e.r[x] != none));
            }
            if (e.k != kernel::phase) {
                CHECK(out.o[0].at(0, 0) == doctest::Approx(expected_v).epsilon(1e-6));
                CHECK(out.o[0].at(5, 0) == doctest::Approx(expected_v).epsilon(1e-6));
            }
        }
    }
}

TEST_CASE("uint16 input: the saturation code and everything above it are saturated") {
    pixel_options opt;
    opt.gain_e_per_dn = 2.0f;
    opt.offset_dn = 100.0f;
    opt.saturation_dn = 4095; // a 12-bit camera
    // electrons = 2 (dn - 100): dn 600 -> 1000 e
    const std::vector<pix> px = {{110, 105, 600, 350},  {4095, 105, 600, 350},
                                 {110, 105, 4095, 350}, {110, 105, 600, 65535},
                                 {110, 105, 100, 100},  {110, 105, 4094, 350}};
    using namespace dtof::kernels::reason;
    for (kernel k : all_kernels) {
        const auto in = row_of<std::uint16_t>(k, px);
        for (const auto& how : all_runners()) {
            INFO(std::string(kernel_name(k)) << ", " << how.name());
            outputs out(k, 6, 1, 0);
            run(how, k, plan_constants::of(test_plan), in, out, opt, 0.0);
            CHECK(out.reason.at(0, 0) == none);
            // h0 saturated: the phase kernel does not read h
            CHECK((out.reason.at(1, 0) & saturated) == (k == kernel::phase ? none : saturated));
            CHECK((out.reason.at(2, 0) & saturated) != 0);
            CHECK(out.reason.at(3, 0) ==
                  (k == kernel::ratio ? none : saturated)); // ratio reads no m90
            // dn == offset: exactly zero electrons on m0 (and m90)
            CHECK((out.reason.at(4, 0) & zero_signal) != 0);
            CHECK((out.reason.at(5, 0) & saturated) == 0);
            if (k == kernel::phase) {
                // m0 = 1000 e, m90 = 500 e: phase atan2(-500, 1000) wrapped, magnitude hypot
                CHECK(out.o[0].at(0, 0) == doctest::Approx(two_pi - std::atan(0.5)).epsilon(1e-6));
                CHECK(out.o[2].at(0, 0) ==
                      doctest::Approx(std::hypot(1000.0, 500.0)).epsilon(1e-6));
            }
        }
    }
}

TEST_CASE("the row pool gives the same bits as one thread") {
    std::mt19937 g(11);
    std::uniform_real_distribution<float> u(-2e4f, 2e4f);
    const int w = 203, h = 37;
    pixel_options opt;
    opt.max_speed_mps = 500.0f;
    row_pool pool(3);
    CHECK(pool.size() == 3);
    for (kernel k : all_kernels) {
        inputs<float> in;
        for (int i = 0; i < input_count(k); ++i) {
            in.p.emplace_back(w, h, 1, 0.0f);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    in.p.back().at(x, y) = u(g) * (i < input_count(k) - 2 ? 0.03f : 1.0f);
        }
        for (const auto& how : all_runners()) {
            INFO(std::string(kernel_name(k)) << ", " << how.name());
            outputs one(k, w, h, 1), many(k, w, h, 1);
            run(how, k, plan_constants::of(test_plan), in, one, opt, 1e-3);
            auto threaded = opt;
            threaded.pool = &pool;
            run(how, k, plan_constants::of(test_plan), in, many, threaded, 1e-3);
            for (std::size_t i = 0; i < one.o.size(); ++i)
                CHECK(std::memcmp(one.o[i].data.data(), many.o[i].data.data(),
                                  one.o[i].data.size() * sizeof(float)) == 0);
            CHECK(one.reason.data == many.reason.data);
        }
    }
    // more threads than rows
    row_pool wide(8);
    inputs<float> in;
    for (int i = 0; i < 2; ++i)
        in.p.emplace_back(5, 2, 0, 1000.0f + 10.0f * i);
    outputs a(kernel::phase, 5, 2, 0), b(kernel::phase, 5, 2, 0);
    pixel_options o2;
    run(runner{runner::dispatched, best_isa()}, kernel::phase, plan_constants::of(test_plan), in, a,
        o2, 0.0);
    o2.pool = &wide;
    run(runner{runner::dispatched, best_isa()}, kernel::phase, plan_constants::of(test_plan), in, b,
        o2, 0.0);
    CHECK(a.o[0].data == b.o[0].data);
}

TEST_CASE("bad calls are rejected before any pixel is touched") {
    std::vector<float> h(64, 1.0f), m(64, 1000.0f), v(64, -7.0f);
    std::vector<std::uint8_t> r(64, 9);
    const auto pc = plan_constants::of(test_plan);
    auto untouched = [&] {
        for (float x : v)
            if (x != -7.0f) return false;
        for (auto x : r)
            if (x != 9) return false;
        return true;
    };
    const image_view<const float> h8(h.data(), 8, 8), m8(m.data(), 8, 8);
    const velocity_maps out{{v.data(), 8, 8}, {r.data(), 8, 8}};
    for (isa which : available_isas()) {
        INFO(isa_name(which));
        auto call = [&](ratio_planes<float> in, velocity_maps o, pixel_options opt = {}) {
            return error_of([&] { dispatched::ratio_velocity(pc, in, o, opt, which); });
        };
        CHECK(has(call({h8, {m.data(), 8, 7}}, out),
                  "input plane homodyne is 8 x 7 but the first input plane is 8 x 8"));
        CHECK(has(call({{h.data(), 8, 8, 6}, m8}, out),
                  "row stride 6 elements is smaller than the width 8"));
        CHECK(has(call({{nullptr, 8, 8}, m8}, out),
                  "input plane heterodyne has a null pixel pointer"));
        CHECK(has(call({h8, m8}, {{v.data(), 4, 8}, {}}), "output map velocity"));
        CHECK(has(call({h8, m8}, {{v.data(), 8, 8}, {r.data(), 8, 4}}), "reason mask"));
        pixel_options o;
        o.saturation_mask = image_view<const std::uint8_t>(r.data(), 7, 8);
        CHECK(has(call({h8, m8}, out, o), "saturation mask"));
        o = {};
        o.max_speed_mps = 0.0f;
        CHECK(has(call({h8, m8}, out, o), "max_speed_mps"));
        o = {};
        o.gain_e_per_dn = 0.0f;
        CHECK(has(call({h8, m8}, out, o), "gain_e_per_dn"));
        o = {};
        o.min_magnitude_e = -1.0f;
        CHECK(has(call({h8, m8}, out, o), "min_magnitude_e"));
        // alignment, where it is required
        o = {};
        o.require_aligned = true;
        const image_view<const float> shifted(h.data() + 1, 8, 7);
        const image_view<const float> m87(m.data(), 8, 7);
        CHECK(has(call({shifted, m87}, {{v.data(), 8, 7}, {}}, o), "is not aligned to"));
        CHECK(untouched());
        // a bad plan and a bad time
        CHECK(has(error_of([&] {
                      dispatched::ratio_velocity(plan_constants{}, {h8, m8}, out, {}, which);
                  }),
                  "plan beat"));
        CHECK(has(error_of([&] {
                      dispatched::corrected_depth(pc, ratio_depth_planes<float>{h8, m8, m8},
                                                  corrected_maps{{v.data(), 8, 8}, {}, {}, {}, {}},
                                                  NAN, {}, which);
                  }),
                  "t_mid - t_ref"));
        CHECK(untouched());
    }
    // an instruction set that is not in the library, or not on this CPU
    bool found_missing = false;
    for (isa which : {isa::sse2, isa::sse4_2, isa::avx2, isa::avx512bw, isa::native}) {
        const auto av = available_isas();
        if (std::find(av.begin(), av.end(), which) != av.end()) continue;
        found_missing = true;
        CHECK(has(error_of([&] {
                      dispatched::ratio_velocity(pc, {h8, m8}, out, {}, which);
                  }),
                  "instruction set " + std::string(isa_name(which))));
    }
    CHECK(found_missing); // "native" is only compiled where no x86 set is
    CHECK(untouched());
    // header-only paths check the same way
    CHECK(has(error_of([&] {
                  ratio_velocity<test_plan>(ratio_planes<float>{h8, {m.data(), 7, 8}}, out);
              }),
              "input plane homodyne"));
    CHECK(untouched());
}

TEST_CASE("aligned mode accepts aligned buffers and gives the unaligned result") {
    const int w = 40, h = 3, stride = 48; // 192-byte rows: a multiple of every vector width
    alignas(64) static float hb[stride * h], mb[stride * h], out_a[stride * h], out_u[stride * h];
    for (int i = 0; i < stride * h; ++i) {
        mb[i] = 1000.0f + static_cast<float>(i);
        hb[i] = 0.01f * mb[i] * static_cast<float>(i % 7 - 3);
    }
    const ratio_planes<float> in{{hb, w, h, stride}, {mb, w, h, stride}};
    for (isa which : available_isas()) {
        pixel_options aligned;
        aligned.require_aligned = true;
        dispatched::ratio_velocity(plan_constants::of(test_plan), in, {{out_a, w, h, stride}, {}},
                                   aligned, which);
        dispatched::ratio_velocity(plan_constants::of(test_plan), in, {{out_u, w, h, stride}, {}},
                                   {}, which);
        CHECK(std::memcmp(out_a, out_u, sizeof out_a) == 0);
    }
}
