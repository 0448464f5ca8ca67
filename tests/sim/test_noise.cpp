// With sensor noise, the per-pixel velocity RMSE over a large flat target
// against the Cramer-Rao bound for that target's photon count. The bound is
// derived here from first principles (the ratio's delta method,
// var(r) = (sigma_h^2 + r^2 sigma_m^2) / m^2 with sigma^2 = A + B + 2 read^2 +
// 2 q^2 / 12) and cross-checked with dtof::cramer_rao_bound.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "dtof/estimate/crlb.hpp"
#include "dtof/estimate/phase.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "dtof/sim/sim.hpp"
#include "dtof/sim/write.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

constexpr int W = 96, H = 72;
constexpr int half_window = 24; // the central 48 x 48 pixels

struct outcome {
    double rmse = 0;          ///< measured velocity RMSE [m/s]
    double bound = 0;         ///< sqrt(mean CRLB^2), first principles [m/s]
    double library_bound = 0; ///< the same from dtof::cramer_rao_bound
    std::size_t pixels = 0;
};

outcome run(plan_kind plan, double depth_m, std::uint64_t seed) {
    auto p = pmd19k();
    p.camera.width = W;
    p.camera.height = H;
    p.camera.intrinsics = {140.0, (W - 1) / 2.0, (H - 1) / 2.0};
    p.light.photons_per_s_at_1m *=
        3.0; // ~ 3.5e4 photo-electrons per exposure: shot noise dominates
    device dev{p.camera, p.sensor, p.light};
    const auto fplan = make_plan(p.frequency_hz, p.exposure_s);
    meta_request r;
    r.plan = fplan;
    r.subframes = plan;
    r.layout = "dual_sensor";
    r.width = W;
    r.height = H;
    r.timing.simultaneous = true;
    r.registration = affine2{}; // identity: no resampling of sensor 1
    const auto meta = make_meta(r);

    // the same photon count at every depth: albedo grows with d^2
    scene sc;
    sc.add("wall",
           wall_at(depth_m, albedo_pattern::plain(0.9 * (depth_m / 2.5) * (depth_m / 2.5))));
    render_options quiet;
    quiet.noise = false;
    render_options noisy;
    noisy.seed = seed;
    const auto expected = render(sc, dev, meta, dual_sensor{}, quiet);
    const auto measured = render(sc, dev, meta, dual_sensor{}, noisy);
    reconstruct_options o;
    o.threads = 2;
    o.max_speed_mps = 1e5; // raw pixels are noisy by nature (tens of m/s): no truncation
    const auto rec = dtof::reconstruct(measured.cap, o);
    REQUIRE(rec.used ==
            (plan == plan_kind::three ? estimator_kind::ratio : estimator_kind::quadrature));

    // the nominal model the reconstruction assumes, for the library's bound
    const measurement_model<> model = sinusoidal_model(fplan);
    std::vector<exposure_window> windows;
    for (const auto& s : meta.subframes)
        windows.push_back(model.window(s.sensor_frequency_hz, s.phase_rad, s.start_s));
    const pixel_model<sinusoid, sinusoid> pm(model, windows, meta.reference_time_s);

    const double T = fplan.exposure_s();
    const double q = dev.sensor.gain_e_per_dn, read = dev.sensor.read_noise_e;
    const double dv_dr =
        speed_of_light * fplan.beat_rad_s() / (2.0 * fplan.illumination_rad_s()); // at r = 0
    outcome out;
    double se = 0, bound2 = 0, lib2 = 0;
    for (int y = H / 2 - half_window; y < H / 2 + half_window; ++y)
        for (int x = W / 2 - half_window; x < W / 2 + half_window; ++x) {
            const std::size_t i = std::size_t(y * W + x);
            REQUIRE(rec.reason[i] == pixel_reason::ok);
            // sigma of A - B: Poisson in both buckets (their sum), read noise and
            // quantisation in both
            const double sum = expected.cap.intensity.plane(0)[i];
            const double sigma = std::sqrt(sum + 2 * read * read + 2 * q * q / 12.0);
            // static wall: m_0 = a T/2 cos(phi), m_90 = -a T/2 sin(phi), r = 0
            const double a = measured.truth.amplitude[i];
            const double phi = phase_of_depth(fplan, measured.truth.depth_m[i]);
            const double m0 = 0.5 * a * T * std::cos(phi);
            const double denominator = plan == plan_kind::three ? std::fabs(m0) : 0.5 * a * T;
            const double crlb_v = sigma / denominator * std::fabs(dv_dr);
            const auto lib = cramer_rao_bound(pm, pixel_parameters{a, phi, 0.0}, sigma);
            const double v = rec.velocity_mps[i] - measured.truth.velocity_mps[i];
            se += v * v;
            bound2 += crlb_v * crlb_v;
            lib2 += lib.velocity_mps * lib.velocity_mps;
            ++out.pixels;
        }
    out.rmse = std::sqrt(se / out.pixels);
    out.bound = std::sqrt(bound2 / out.pixels);
    out.library_bound = std::sqrt(lib2 / out.pixels);
    return out;
}

} // namespace

TEST_CASE("3-subframe ratio, simultaneous: RMSE within 15 % of the bound at two depths 3x apart in "
          "precision") {
    // 2.5 m puts the homodyne phase at pi (|cos| = 1); 1.49 m near pi/2 + 0.3 (|cos| ~ 0.3)
    const auto near_peak = run(plan_kind::three, 2.5, 21);
    const auto near_null = run(plan_kind::three, 1.49, 22);
    MESSAGE("3-subframe at 2.5 m: RMSE " << near_peak.rmse << " m/s, bound " << near_peak.bound
                                         << " (library " << near_peak.library_bound << ")");
    MESSAGE("3-subframe at 1.49 m: RMSE " << near_null.rmse << " m/s, bound " << near_null.bound
                                          << " (library " << near_null.library_bound << ")");
    CHECK(near_null.bound > 3.0 * near_peak.bound);
    for (const auto& o : {near_peak, near_null}) {
        CHECK(o.library_bound == doctest::Approx(o.bound).epsilon(0.02));
        CHECK(o.rmse == doctest::Approx(o.bound).epsilon(0.15));
    }
}

TEST_CASE("quadrature plan: the same RMSE at both depths, within 15 % of its bound") {
    const auto a = run(plan_kind::quadrature, 2.5, 31);
    const auto b = run(plan_kind::quadrature, 1.49, 32);
    MESSAGE("quadrature at 2.5 m: RMSE " << a.rmse << " m/s, bound " << a.bound << " (library "
                                         << a.library_bound << ")");
    MESSAGE("quadrature at 1.49 m: RMSE " << b.rmse << " m/s, bound " << b.bound << " (library "
                                          << b.library_bound << ")");
    CHECK(a.bound == doctest::Approx(b.bound).epsilon(0.05));
    CHECK(a.rmse == doctest::Approx(b.rmse).epsilon(0.15));
    for (const auto& o : {a, b}) {
        CHECK(o.library_bound == doctest::Approx(o.bound).epsilon(0.02));
        CHECK(o.rmse == doctest::Approx(o.bound).epsilon(0.15));
    }
}
