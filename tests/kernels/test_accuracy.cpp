// Every kernel, run every way this build and CPU allow (each dispatched
// instruction set, each folded-plan instruction set, header-only), against
// the double-precision reference: random and physically generated inputs,
// float32 and uint16, tails, strided views.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include <dtof/model/forward.hpp>

#include "support.hpp"

using namespace kt;

namespace {

/// Electrons of each input of kernel k for one pixel: a phasor M, a ratio r, H = r M (+ a little
/// disagreement so the quadrature fit has a residual).
struct pixel_source {
    double m0, m90, h0, h90;
};

std::vector<double> arrange(kernel k, const pixel_source& s) {
    const double role[4] = {s.h0, s.h90, s.m0, s.m90};
    std::vector<double> v;
    for (int i = 0; i < input_count(k); ++i)
        v.push_back(role[input_role(k, i)]);
    return v;
}

/// Random but plausible pixels, with a share of zeros, weak and out-of-range ones.
pixel_source random_pixel(std::mt19937& g, double scale) {
    std::uniform_real_distribution<double> u(-1.0, 1.0), r(-0.5, 0.3), kind(0.0, 1.0);
    pixel_source s{scale * u(g), scale * u(g), 0, 0};
    const double which = kind(g);
    if (which < 0.03) s.m0 = 0.0;                   // ratio denominator zero
    if (which > 0.97) s.m0 = s.m90 = 0.0;           // no signal at all
    if (which > 0.05 && which < 0.08) s.m0 *= 1e-3; // weak
    double ratio = r(g);
    if (which > 0.90 && which < 0.92) ratio = 1.0 + kind(g); // beyond the pole
    s.h0 = ratio * s.m0 + 1e-3 * scale * u(g);
    s.h90 = ratio * s.m90 + 1e-3 * scale * u(g);
    return s;
}

/// One pixel from the exact forward model: all four subframes start at t = 0
/// (simultaneous, as on a dual-sensor or ideal camera).
struct truth {
    double distance, velocity, amplitude;
};
pixel_source physical_pixel(const truth& t, double electrons_per_unit) {
    const auto model = sinusoidal_model(test_plan, electrons_per_unit);
    const auto light = received_light::colocated(t.amplitude, 0.3, t.distance, t.velocity, 0.0);
    const double fh = test_plan.heterodyne_hz(), fg = test_plan.illumination_hz();
    auto measure = [&](double f, double psi) {
        return model.difference(model.window(f, psi, 0.0), light);
    };
    return {measure(fg, 0.0), measure(fg, pi / 2), measure(fh, 0.0), measure(fh, pi / 2)};
}

template <class S>
S to_sample(double e, const pixel_options& opt) {
    if constexpr (std::is_same_v<S, float>) {
        return static_cast<float>(e);
    } else {
        const double dn = std::nearbyint(e / opt.gain_e_per_dn + opt.offset_dn);
        return static_cast<std::uint16_t>(std::clamp(dn, 0.0, 65535.0));
    }
}

template <class S>
inputs<S> make_inputs(kernel k, int w, int h, int pad,
                      const std::function<pixel_source(int, int)>& f, const pixel_options& opt) {
    inputs<S> in;
    for (int i = 0; i < input_count(k); ++i)
        in.p.emplace_back(w, h, pad, S(77));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const auto e = arrange(k, f(x, y));
            for (int i = 0; i < input_count(k); ++i)
                in.p[std::size_t(i)].at(x, y) = to_sample<S>(e[i], opt);
        }
    return in;
}

/// Runs kernel k every way and compares each result pixel by pixel with the reference.
template <class S>
comparison check_all_runners(kernel k, const inputs<S>& in, const pixel_options& opt, double dt,
                             bool require_reasons_match = true) {
    const int w = in.p[0].width, h = in.p[0].height, pad = in.p[0].pad;
    const auto pc = plan_constants::of(test_plan);
    const double range = test_plan.unambiguous_range_m();
    comparison total;
    for (const auto& how : all_runners()) {
        INFO("kernel " << std::string(kernel_name(k)) << ", " << how.name() << ", "
                       << (std::is_same_v<S, float> ? "float32" : "uint16") << ", " << w << " x "
                       << h);
        outputs out(k, w, h, pad);
        run(how, k, pc, in, out, opt, dt);
        comparison c;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const auto ref = expected(test_plan, k, in, x, y, opt, dt);
                const std::uint8_t got = out.reason.at(x, y);
                ++c.compared;
                if (!marginal(ref, k, opt)) {
                    ++c.reasons_checked;
                    if (require_reasons_match && got != ref.reason) {
                        INFO("pixel (" << x << ", " << y << "): reason " << describe_reason(got)
                                       << ", reference " << describe_reason(ref.reason));
                        CHECK(got == ref.reason);
                    }
                }
                for (int i = 0; i < output_count(k); ++i) {
                    const float v = out.o[std::size_t(i)].at(x, y);
                    if (got != reason::none) {
                        if (!std::isnan(v)) {
                            INFO("pixel (" << x << ", " << y << ") output " << i);
                            CHECK(std::isnan(v)); // invalid: NaN in every output
                        }
                        continue;
                    }
                    if (!std::isfinite(v)) {
                        INFO("pixel (" << x << ", " << y << ") output " << i << " = " << v);
                        CHECK(std::isfinite(v)); // no NaN leaks into valid pixels
                        continue;
                    }
                    if (ref.reason != reason::none) continue; // a marginal pixel the kernel kept
                    const double e = expected_output(k, ref, i);
                    switch (quantity_of(k, i)) {
                    case quantity::velocity: {
                        const double err = std::fabs(v - e),
                                     tol = velocity_rel * std::fabs(e) + velocity_abs;
                        c.worst_velocity_excess = std::max(c.worst_velocity_excess, err / tol);
                        if (err > tol) {
                            INFO("pixel (" << x << ", " << y << ") velocity " << v << " reference "
                                           << e);
                            CHECK(err <= tol);
                        }
                        break;
                    }
                    case quantity::phase: {
                        const double err = phase_difference(v, e);
                        c.worst_phase = std::max(c.worst_phase, err);
                        CHECK(v >= 0.0f);
                        CHECK(v < two_pi);
                        if (err > phase_tol) {
                            INFO("pixel (" << x << ", " << y << ") phase " << v << " reference "
                                           << e);
                            CHECK(err <= phase_tol);
                        }
                        break;
                    }
                    case quantity::depth: {
                        double err = std::fabs(v - e);
                        err = std::min(err, std::fabs(err - range));
                        c.worst_depth = std::max(c.worst_depth, err);
                        if (err > depth_tol(test_plan)) {
                            INFO("pixel (" << x << ", " << y << ") depth " << v << " reference "
                                           << e);
                            CHECK(err <= depth_tol(test_plan));
                        }
                        break;
                    }
                    case quantity::magnitude: {
                        const double err = std::fabs(v - e) / std::fabs(e);
                        c.worst_magnitude_rel = std::max(c.worst_magnitude_rel, err);
                        if (err > magnitude_rel) {
                            INFO("pixel (" << x << ", " << y << ") magnitude " << v << " reference "
                                           << e);
                            CHECK(err <= magnitude_rel);
                        }
                        break;
                    }
                    }
                }
                if (got == reason::none) ++c.valid;
            }
        // nothing written into the row padding
        for (int y = 0; y < h; ++y)
            for (int x = w; x < w + pad; ++x) {
                for (const auto& o : out.o)
                    CHECK(o.at(x, y) == -12345.0f);
                CHECK(out.reason.at(x, y) == 0xEE);
            }
        total.compared += c.compared;
        total.valid += c.valid;
        total.reasons_checked += c.reasons_checked;
        total.worst_phase = std::max(total.worst_phase, c.worst_phase);
        total.worst_velocity_excess =
            std::max(total.worst_velocity_excess, c.worst_velocity_excess);
        total.worst_magnitude_rel = std::max(total.worst_magnitude_rel, c.worst_magnitude_rel);
        total.worst_depth = std::max(total.worst_depth, c.worst_depth);
    }
    return total;
}

pixel_options random_options() {
    pixel_options opt;
    opt.min_magnitude_e = 100.0f;
    opt.max_speed_mps = 1000.0f;
    return opt;
}

} // namespace

TEST_CASE("the build and CPU offer the expected instruction sets") {
    const auto compiled = compiled_isas();
    const auto available = available_isas();
    std::string list;
    for (isa i : available)
        list += std::string(isa_name(i)) + " ";
    MESSAGE("available instruction sets: " << list << "(best " << isa_name(best_isa()) << ")");
    REQUIRE_FALSE(available.empty());
    CHECK(best_isa() == available.back());
#if defined(__x86_64__)
    CHECK(std::find(available.begin(), available.end(), isa::sse2) != available.end());
    // every instruction set the compiler's own CPU check reports must be compiled and available
    if (__builtin_cpu_supports("avx512bw"))
        CHECK(std::find(available.begin(), available.end(), isa::avx512bw) != available.end());
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
        CHECK(std::find(available.begin(), available.end(), isa::avx2) != available.end());
#endif
    CHECK(isa_from_name("avx2") == isa::avx2);
    CHECK_FALSE(isa_from_name("mmx").has_value());
}

TEST_CASE("random inputs, float32: every kernel, every instruction set") {
    for (kernel k : all_kernels) {
        std::mt19937 g(1234 + static_cast<unsigned>(k));
        const auto opt = random_options();
        const auto in = make_inputs<float>(
            k, 61, 13, 3, [&](int, int) { return random_pixel(g, 2e4); }, opt);
        const auto c = check_all_runners(k, in, opt, 2.5e-3);
        MESSAGE(std::string(kernel_name(k))
                << ": valid " << c.valid << " of " << c.compared << ", worst phase "
                << c.worst_phase << " rad, velocity error / tolerance " << c.worst_velocity_excess
                << ", magnitude rel " << c.worst_magnitude_rel);
        CHECK(c.valid > c.compared / 2);
        CHECK(c.valid < c.compared); // some pixels are invalid on purpose
    }
}

TEST_CASE("random inputs, uint16 with gain and offset: every kernel, every instruction set") {
    for (kernel k : all_kernels) {
        std::mt19937 g(99 + static_cast<unsigned>(k));
        auto opt = random_options();
        opt.gain_e_per_dn = 0.5f;
        opt.offset_dn = 32768.0f;
        opt.saturation_dn = 64000;
        const auto in = make_inputs<std::uint16_t>(
            k, 45, 9, 5, [&](int, int) { return random_pixel(g, 1.6e4); }, opt);
        const auto c = check_all_runners(k, in, opt, -1.0e-3);
        CHECK(c.valid > c.compared / 2);
    }
}

TEST_CASE("physical inputs from the exact forward model") {
    // kappa so that the homodyne magnitude a T / 2 is 2e4 electrons at a = 1
    const double kappa = 2e4 / (0.5 * test_plan.exposure_s());
    std::mt19937 g(7);
    std::uniform_real_distribution<double> d(0.3, 4.6), v(-90.0, 90.0), a(0.2, 1.0);
    const int w = 40, h = 10;
    std::vector<truth> t(std::size_t(w) * h);
    for (auto& p : t)
        p = {d(g), v(g), a(g)};
    auto src = [&](int x, int y) { return physical_pixel(t[std::size_t(y) * w + x], kappa); };
    const double t_mid = 0.5 * test_plan.exposure_s(); // homodyne midpoint; t_ref = 0
    pixel_options opt;
    opt.max_speed_mps = 200.0f;
    for (kernel k : all_kernels) {
        const auto in = make_inputs<float>(k, w, h, 0, src, opt);
        const auto c = check_all_runners(k, in, opt, t_mid);
        MESSAGE(std::string(kernel_name(k))
                << " (physical): worst phase " << c.worst_phase
                << " rad, velocity error / tolerance " << c.worst_velocity_excess
                << ", magnitude rel " << c.worst_magnitude_rel << ", depth " << c.worst_depth
                << " m");
    }

    // And against the truth itself, through the best instruction set. The kernels invert the
    // difference-term ratio, so h carries the sum-frequency terms' relative 1 / (k + l) (and the
    // ratio kernel loses precision where cos X ~ 0, so only |m| > 0.2 a T / 2 is compared).
    const auto pc = plan_constants::of(test_plan);
    const double sum_terms = 2.0 / static_cast<double>(test_plan.k + test_plan.l);
    {
        const auto in = make_inputs<float>(kernel::corrected4, w, h, 0, src, opt);
        outputs out(kernel::corrected4, w, h, 0);
        run(runner{runner::dispatched, best_isa()}, kernel::corrected4, pc, in, out, opt, t_mid);
        double worst_v = 0, worst_d = 0, worst_a = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const auto& tr = t[std::size_t(y) * w + x];
                REQUIRE(out.reason.at(x, y) == reason::none);
                worst_v = std::max(worst_v, std::fabs(out.o[0].at(x, y) - tr.velocity) /
                                                (sum_terms * std::fabs(tr.velocity) + 1e-3));
                worst_d = std::max(worst_d, std::fabs(out.o[2].at(x, y) - tr.distance));
                worst_a =
                    std::max(worst_a, std::fabs(out.o[3].at(x, y) / (kappa * tr.amplitude) - 1.0));
            }
        MESSAGE("corrected_depth/4 against the truth: velocity error / (2 v / (k + l) + 1e-3 m/s) "
                << worst_v << ", depth " << worst_d << " m, amplitude relative " << worst_a);
        CHECK(worst_v <= 1.0);
        CHECK(worst_d < 1e-5); // the depth at t_ref = 0 is the distance: the midpoint phase moved
                               // back by dw T / 2
        CHECK(worst_a < 1e-5);
    }
    {
        const auto in = make_inputs<float>(kernel::ratio, w, h, 0, src, opt);
        outputs out(kernel::ratio, w, h, 0);
        run(runner{runner::dispatched, best_isa()}, kernel::ratio, pc, in, out, opt, 0.0);
        int compared = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const auto& tr = t[std::size_t(y) * w + x];
                const double m = in.p[1].at(x, y);
                if (std::fabs(m) < 0.2 * kappa * tr.amplitude * 0.5 * test_plan.exposure_s())
                    continue;
                ++compared;
                const double tol = 5.0 * sum_terms * std::fabs(tr.velocity) / 0.2 + 1e-3;
                CHECK(std::fabs(out.o[0].at(x, y) - tr.velocity) <= tol);
            }
        CHECK(compared > w * h / 2);
    }
}

TEST_CASE("tails and strides: widths 1..17, padded rows, nothing read or written past a row") {
    for (kernel k : all_kernels)
        for (int w = 1; w <= 17; ++w) {
            std::mt19937 g(static_cast<unsigned>(w) * 31 + static_cast<unsigned>(k));
            const auto opt = random_options();
            const int pad = (w % 3) * 2 + 1;
            const auto in = make_inputs<float>(
                k, w, 3, pad, [&](int, int) { return random_pixel(g, 1e4); }, opt);
            check_all_runners(k, in, opt, 1e-3);
            const auto in16 = make_inputs<std::uint16_t>(
                k, w, 2, pad, [&](int, int) { return random_pixel(g, 1e4); }, opt);
            check_all_runners(k, in16, opt, 1e-3);
        }
}

TEST_CASE("a pixel's result does not depend on its position in the row") {
    // The same pixel in the vector body and in the tail gives the same bits.
    const auto opt = random_options();
    std::mt19937 g(3);
    const auto s = random_pixel(g, 1e4);
    for (kernel k : all_kernels) {
        const auto in = make_inputs<float>(
            k, 19, 1, 0, [&](int, int) { return s; }, opt);
        for (const auto& how : all_runners()) {
            outputs out(k, 19, 1, 0);
            run(how, k, plan_constants::of(test_plan), in, out, opt, 1e-3);
            for (int i = 0; i < output_count(k); ++i)
                for (int x = 1; x < 19; ++x) {
                    const float a = out.o[std::size_t(i)].at(0, 0),
                                b = out.o[std::size_t(i)].at(x, 0);
                    CHECK(std::memcmp(&a, &b, sizeof a) == 0);
                }
        }
    }
}
