// The closed forms of dtof::reconstruct (ratio and quadrature in the SIMD
// kernels, then the validity and sigma maps in float): every map the same bit
// for bit on 1, 2 and 5 threads; the sigma maps against the double-precision
// delta method of estimate/uncertainty.hpp, evaluated here at the
// measurements demultiplexed through the layout with their shot noise from
// the intensity planes; and the low_signal test against the same measurements.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "dtof/estimate/uncertainty.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "dtof/sim/sim.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

// an odd width: rows end in a partial SIMD batch
constexpr int W = 97, H = 61;

simulation noisy_capture(const std::string& layout, plan_kind kind, std::uint64_t seed) {
    auto p = pmd19k();
    p.camera.width = W;
    p.camera.height = H;
    p.camera.intrinsics = {84.0, (W - 1) / 2.0, (H - 1) / 2.0};
    p.sensor.adc_bits = 16;
    set_full_well(p.sensor, 4e7);
    set_light_electrons(p.light, p.sensor, 2e7, p.exposure_s);
    meta_request r;
    r.plan = make_plan(p.frequency_hz, p.exposure_s);
    r.subframes = kind;
    r.layout = layout;
    r.width = W;
    r.height = H;
    r.camera = p.camera.intrinsics;
    r.timing.simultaneous = true;
    const capture_meta meta = make_meta(r);
    render_options o;
    o.supersampling = 1;
    o.seed = seed;
    return render(make_scene("target"), device{p.camera, p.sensor, p.light}, meta, layout_of(meta),
                  o);
}

bool same_bits(const image_buffer<float>& a, const image_buffer<float>& b) {
    return a.pixels.size() == b.pixels.size() &&
           std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

} // namespace

TEST_CASE("the closed forms: the same bits on 1, 2 and 5 threads") {
    for (const std::string layout : {"sequential", "dual_sensor"})
        for (plan_kind kind : {plan_kind::quadrature, plan_kind::three})
            for (bool intensity : {true, false}) {
                CAPTURE(layout);
                CAPTURE(int(kind));
                CAPTURE(intensity);
                auto sim = noisy_capture(layout, kind, 3);
                if (!intensity) {
                    sim.cap.intensity = raw_planes{};
                    sim.cap.meta.intensity.reset();
                }
                reconstruct_options o;
                o.threads = 1;
                const auto one = dtof::reconstruct(sim.cap, o);
                REQUIRE(one.used == (kind == plan_kind::quadrature ? estimator_kind::quadrature
                                                                   : estimator_kind::ratio));
                CHECK(one.valid() > one.reason.pixels.size() / 2);
                for (int threads : {2, 5}) {
                    o.threads = threads;
                    const auto many = dtof::reconstruct(sim.cap, o);
                    CAPTURE(threads);
                    CHECK(many.reason.pixels == one.reason.pixels);
                    CHECK(many.counts == one.counts);
                    CHECK(same_bits(many.velocity_mps, one.velocity_mps));
                    CHECK(same_bits(many.depth_m, one.depth_m));
                    CHECK(same_bits(many.amplitude, one.amplitude));
                    CHECK(same_bits(many.velocity_sigma_mps, one.velocity_sigma_mps));
                    CHECK(same_bits(many.depth_sigma_m, one.depth_sigma_m));
                }
            }
}

TEST_CASE("the closed forms' sigma maps and low_signal test against the delta method in double") {
    for (const std::string layout : {"sequential", "dual_sensor"})
        for (plan_kind kind : {plan_kind::quadrature, plan_kind::three}) {
            CAPTURE(layout);
            CAPTURE(int(kind));
            const auto sim = noisy_capture(layout, kind, 9);
            const capture& cap = sim.cap;
            const capture_meta& meta = cap.meta;
            const bool quad = kind == plan_kind::quadrature;
            const plan_roles roles = find_roles(meta);
            const any_layout lay = layout_of(meta);
            // the measurements h0, m0, m90 (, h90) and their variances, demultiplexed here
            const std::size_t n = std::size_t(W) * H;
            const int used[4] = {roles.h0, roles.m0, roles.m90, roles.h90};
            std::vector<std::vector<float>> value(4, std::vector<float>(n)),
                variance(4, std::vector<float>(n));
            std::vector<std::uint8_t> valid(n);
            for (int k = 0; k < (quad ? 4 : 3); ++k) {
                std::vector<float> sum(n), scale(n);
                lay.demultiplex(meta, cap.raw, used[k], image_view<float>(value[k].data(), W, H),
                                image_view<std::uint8_t>(valid.data(), W, H),
                                image_view<float>(scale.data(), W, H));
                lay.demultiplex(meta, cap.intensity, used[k], image_view<float>(sum.data(), W, H),
                                image_view<std::uint8_t>(valid.data(), W, H));
                for (std::size_t i = 0; i < n; ++i)
                    variance[k][i] =
                        static_cast<float>(scale[i] * (sum[i] + documented_floor_e2(meta)));
            }
            // the estimator's denominator over its noise sigma; min_snr at its 10th percentile
            auto snr_at = [&](std::size_t i) {
                const double m0 = value[1][i], m90 = value[2][i];
                const double den = quad ? std::hypot(m0, m90) : std::fabs(m0);
                const double den_var =
                    quad ? 0.5 * (variance[1][i] + variance[2][i]) : variance[1][i];
                return den / std::sqrt(den_var);
            };
            std::vector<double> snrs;
            for (std::size_t i = 0; i < n; ++i)
                if (std::isfinite(snr_at(i))) snrs.push_back(snr_at(i));
            std::sort(snrs.begin(), snrs.end());
            reconstruct_options o;
            o.threads = 2;
            o.min_snr = snrs[snrs.size() / 10];
            const auto rec = dtof::reconstruct(cap, o);
            REQUIRE(rec.noise.source == noise_source::intensity);
            const double mid = meta.subframes[std::size_t(roles.m0)].start_s +
                               0.5 * meta.exposure_s - meta.reference_time_s;
            double worst_v = 0, worst_d = 0;
            std::size_t ok = 0, low = 0, low_disagrees = 0;
            for (std::size_t i = 0; i < n; ++i) {
                const pixel_reason r = rec.reason.pixels[i];
                if (r != pixel_reason::ok && r != pixel_reason::low_signal) continue;
                const double h0 = value[0][i], m0 = value[1][i], m90 = value[2][i];
                const double h90 = quad ? value[3][i] : 0.0;
                const double snr = snr_at(i);
                if (r == pixel_reason::low_signal) {
                    ++low;
                    // the float test may differ from this one only at the threshold
                    if (!(snr < o.min_snr * (1 + 1e-5))) ++low_disagrees;
                    continue;
                }
                ++ok;
                if (!(snr >= o.min_snr * (1 - 1e-5))) ++low_disagrees;
                const auto sd = [&](int k) { return std::sqrt(double(variance[k][i])); };
                const estimate_sigma s =
                    quad ? quadrature_sigma(rec.plan, h0, h90, m0, m90,
                                            {sd(0), sd(3), sd(1), sd(2)}, mid)
                         : ratio_sigma(rec.plan, h0, m0, m90, {sd(0), sd(1), sd(2)}, mid);
                REQUIRE(std::isfinite(s.velocity_mps));
                worst_v = std::max(
                    worst_v, std::fabs(rec.velocity_sigma_mps.pixels[i] / s.velocity_mps - 1.0));
                worst_d =
                    std::max(worst_d, std::fabs(rec.depth_sigma_m.pixels[i] / s.depth_m - 1.0));
            }
            const std::string what = layout + (quad ? " quadrature" : " ratio");
            MESSAGE(what << ": min_snr " << o.min_snr << ", " << ok << " ok, " << low
                         << " low_signal; worst relative sigma error velocity " << worst_v
                         << ", depth " << worst_d);
            CHECK(ok > n / 4);
            CHECK(low > 0);
            CHECK(low_disagrees == 0);
            CHECK(worst_v < 1e-4);
            CHECK(worst_d < 1e-4);
        }
}
