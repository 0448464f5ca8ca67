#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <dtof/calibrate/paper_method.hpp>
#include <dtof/estimate/phase.hpp>
#include <dtof/estimate/quadrature.hpp>
#include <dtof/model/forward.hpp>

#include "rig.hpp"

using namespace dtof;

namespace {

const frequency_plan plan = make_plan(30e6, 1.5e-3);
constexpr int W = 16, H = 12;
// subframe indices of the sweep's plan
constexpr int h0 = 0, h90 = 1, m0 = 2, m90 = 3;

harmonic_series sensor_harmonics() {
    return {{{1.0, 0.0}, {0.03, 0.5}, {0.3, pi}, {0.02, 1.1}, {0.18, 0.2}}, 0.0};
}
harmonic_series illumination_harmonics() {
    return {{{1.0, 0.0}, {0.05, 0.3}, {0.25, pi + 0.2}, {0.03, -0.7}, {0.12, 0.1}}, 1.0};
}

// The rig: the exact forward model with hidden harmonics up to the 5th, an
// exposure of T (1 + eps), and per pixel a modulation delay and a gain. All
// four subframes (heterodyne and homodyne at psi = 0 and pi/2) start at 0.
struct sensor_rig {
    measurement_model<harmonic_series, harmonic_series> model;
    double eps = 3e-4;
    std::vector<double> delay_rad, gain, sweep_depth_m;

    explicit sensor_rig(bool ideal = false)
        : model{plan.illumination_hz(), plan.exposure_s(),
                ideal ? harmonic_series{{{1.0, 0.0}}, 0.0} : sensor_harmonics(),
                ideal ? harmonic_series{{{1.0, 0.0}}, 1.0} : illumination_harmonics(),
                2e5 / plan.exposure_s()} {
        rig::gaussian g(7);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                delay_rad.push_back(ideal ? 0.0 : g.uniform(0.0, 0.1));
                gain.push_back(ideal ? 1.0 : g.uniform(0.6, 1.4));
                // a tilted flat target (distance along each ray)
                sweep_depth_m.push_back(2.0 + 0.03 * x + 0.02 * y);
            }
        if (ideal) eps = 0.0;
    }
    std::size_t at(int x, int y) const { return static_cast<std::size_t>(y * W + x); }

    // the four readings of pixel (x, y) for light `s`, every subframe's sensor
    // phase offset by `phase_offset` and its frequency by `df`
    std::array<double, 4> read(int x, int y, received_light s, double phase_offset = 0.0,
                               double df = 0.0) const {
        s.amplitude *= gain[at(x, y)];
        std::array<double, 4> r{};
        for (int j = 0; j < 4; ++j) {
            const double f = (j < 2 ? plan.heterodyne_hz() : plan.illumination_hz()) + df;
            const double psi = (j % 2 ? pi / 2 : 0.0) + phase_offset + delay_rad[at(x, y)];
            r[static_cast<std::size_t>(j)] =
                model.difference({f, psi, 0.0, plan.exposure_s() * (1.0 + eps)}, s);
        }
        return r;
    }

    static capture_meta meta(double phase_offset, double df) {
        capture_meta m;
        m.width = W;
        m.height = H;
        m.exposure_s = plan.exposure_s();
        m.illumination_hz = plan.illumination_hz();
        m.layout = "checkerboard";
        for (int j = 0; j < 4; ++j)
            m.subframes.push_back({(j < 2 ? plan.heterodyne_hz() : plan.illumination_hz()) + df,
                                   (j % 2 ? pi / 2 : 0.0) + phase_offset, 0.0, j % 2,
                                   j < 2 ? pixel_set::even : pixel_set::odd, 0});
        return m;
    }

    sweep_frame sweep_step(double phase_offset, double df) const {
        sweep_frame f;
        f.meta = meta(phase_offset, df);
        f.step.phase_offset_rad = phase_offset;
        f.step.frequency_offset_hz = df;
        for (int j = 0; j < 4; ++j)
            f.values.emplace_back(W, H);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const auto r =
                    read(x, y, received_light::colocated(0.8, 0.5, sweep_depth_m[at(x, y)], 0.0),
                         phase_offset, df);
                for (std::size_t j = 0; j < 4; ++j)
                    f.values[j](x, y) = static_cast<float>(r[j]);
            }
        return f;
    }

    std::vector<sweep_frame> sweep(int phase_steps = 8,
                                   std::vector<double> dfs = {0.0, 4.0, -4.0}) const {
        std::vector<sweep_frame> out;
        for (double df : dfs)
            for (int s = 0; s < phase_steps; ++s)
                out.push_back(sweep_step(two_pi * s / phase_steps, df));
        return out;
    }

    image_buffer<float> target_depth() const {
        image_buffer<float> d(W, H);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x)
                d(x, y) = static_cast<float>(sweep_depth_m[at(x, y)]);
        return d;
    }
};

// The 3-subframe plan of the paper (heterodyne psi = 0, homodyne psi = 0 and pi/2):
// the same frames without the heterodyne psi = pi/2 subframe.
sweep_frame without_h90(sweep_frame f) {
    f.meta.subframes.erase(f.meta.subframes.begin() + h90);
    f.values.erase(f.values.begin() + h90);
    return f;
}

const sensor_rig& the_rig() {
    static const sensor_rig r;
    return r;
}
// The example sweep: 8 phase steps over a turn at df = 0, +4 and -4 Hz.
const std::vector<sweep_frame>& the_sweep() {
    static const std::vector<sweep_frame> s = the_rig().sweep();
    return s;
}
const paper_fit& the_fit() {
    static const paper_fit f = fit_paper_calibration(the_sweep(), the_rig().target_depth().view());
    return f;
}

struct stats {
    double worst = 0.0, sum2 = 0.0;
    std::size_t n = 0;
    void add(double e) {
        worst = std::max(worst, std::fabs(e));
        sum2 += e * e;
        ++n;
    }
    double rms() const { return n ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0; }
};

struct maps {
    image_buffer<float> depth{W, H}, velocity{W, H};
};

// The closed forms on the frame's readings, with or without the calibration
// (static offsets before, response after), as the pipeline applies them.
maps reconstruct(const std::vector<std::array<double, 4>>& readings, const paper_fit* fit) {
    std::array<image_buffer<float>, 4> v{image_buffer<float>(W, H), image_buffer<float>(W, H),
                                         image_buffer<float>(W, H), image_buffer<float>(W, H)};
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (std::size_t j = 0; j < 4; ++j)
                v[j](x, y) = static_cast<float>(readings[static_cast<std::size_t>(y * W + x)][j]);
    if (fit) {
        apply_paper_static_offsets(fit->parameters, h0, v[h0].view(), v[m0].view(), v[m90].view());
        apply_paper_static_offsets(fit->parameters, h90, v[h90].view(), v[m0].view(),
                                   v[m90].view());
    }
    maps out;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            out.depth(x, y) = static_cast<float>(
                depth_of_phase(plan, homodyne_phase(v[m0](x, y), v[m90](x, y)).phase_rad));
            out.velocity(x, y) = static_cast<float>(
                quadrature_velocity(plan, v[h0](x, y), v[h90](x, y), v[m0](x, y), v[m90](x, y)));
        }
    if (fit)
        apply_paper_response(fit->parameters, plan.illumination_hz(), out.depth.view(),
                             out.velocity.view());
    return out;
}

double depth_error(double d, double truth) {
    const double R = plan.unambiguous_range_m();
    return wrap_signed(two_pi * (d - truth) / R) * R / two_pi;
}

// Every pixel sees a target at depth `depth(x, y)` moving at `v`.
template <class Depth>
std::vector<std::array<double, 4>> render(const sensor_rig& r, Depth&& depth, double v) {
    std::vector<std::array<double, 4>> out;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            out.push_back(r.read(x, y, received_light::colocated(0.7, 0.5, depth(x, y), v)));
    return out;
}

} // namespace

TEST_CASE("paper method: sensor phase and frequency offsets as depth and velocity") {
    // pure cosines, exact exposure, no fixed pattern: the conventions alone
    const sensor_rig ideal(true);
    const double d = 1.3, t_mid = 0.5 * plan.exposure_s();
    for (double theta : {0.3, 2.0, 4.5}) {
        const auto r = ideal.read(0, 0, received_light::colocated(0.7, 0.5, d, 0.0), theta);
        const double measured = homodyne_phase(r[m0], r[m90]).phase_rad;
        // a sensor phase offset reads as a larger phase, as a larger depth would
        CHECK(std::fabs(wrap_signed(measured - (phase_of_depth(plan, d) + theta))) < 1e-6);
    }
    for (double df : {4.0, -4.0, 40.0}) {
        const auto r = ideal.read(0, 0, received_light::colocated(0.7, 0.5, d, 0.0), 0.0, df);
        const double v = -speed_of_light * df / (2.0 * plan.illumination_hz());
        // a sensor frequency offset df on a static target reads as v = -c df / (2 f_g) ...
        // up to the sum-frequency terms (relative 1 / (k + l)), which it shifts the other
        // way: measured 2.7e-5 relative, i.e. 5.4e-4 m/s at 20 m/s
        const double emulated = quadrature_velocity(plan, r[h0], r[h90], r[m0], r[m90]);
        MESSAGE("df = " << df << " Hz: " << emulated << " m/s for v = " << v << " m/s");
        CHECK(std::fabs(emulated - v) < 4e-5 * std::fabs(v));
        // ... exactly as a target moving at v does
        const auto moving = ideal.read(0, 0, received_light::colocated(0.7, 0.5, d, v));
        CHECK(std::fabs(
                  quadrature_velocity(plan, moving[h0], moving[h90], moving[m0], moving[m90]) - v) <
              1e-6 * std::fabs(v) + 1e-6);
        // and the homodyne phase drifts as 2 pi df t_mid
        const double measured = homodyne_phase(r[m0], r[m90]).phase_rad;
        CHECK(std::fabs(wrap_signed(measured - phase_of_depth(plan, d) - two_pi * df * t_mid)) <
              1e-5);
    }
}

TEST_CASE("paper method: the fit on a sweep of 8 phase steps at df = 0, +4, -4 Hz") {
    const paper_fit& fit = the_fit();
    const auto& P = fit.parameters;
    REQUIRE(P.static_offsets.size() == 2);
    CHECK(P.static_offsets[0].subframe == h0);
    CHECK(P.static_offsets[1].subframe == h90);
    CHECK(P.static_offsets[0].per_magnitude.size() == 128);
    CHECK(P.phase_polynomial.planes == 6);
    CHECK(P.phase_polynomial.width == W);
    CHECK(P.phase_polynomial.height == H);
    CHECK(fit.residuals.pixels == static_cast<std::size_t>(W * H));
    CHECK(fit.residuals.readings == static_cast<std::size_t>(8 * W * H));
    CHECK(std::isnan(fit.residuals.normalised_rms)); // no variances in this sweep
    CHECK(fit.steps.size() == 24);
    // the fixed pattern: the pixel's delay (plus the mean of the harmonics' wiggle)
    stats fp;
    double gain_lo = 10, gain_hi = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            fp.add(fit.fixed_pattern_rad(x, y) - the_rig().delay_rad[the_rig().at(x, y)]);
            gain_lo = std::min(gain_lo, static_cast<double>(P.doppler_gain(x, y)));
            gain_hi = std::max(gain_hi, static_cast<double>(P.doppler_gain(x, y)));
        }
    MESSAGE("fixed pattern - delay: worst " << fp.worst << " rad; Doppler gains " << gain_lo
                                            << " .. " << gain_hi << "; rms_e "
                                            << fit.residuals.rms_e << " e");
    // measured: 0.0031 rad (the wiggle's mean over 8 steps), gains 1.00021 .. 1.00039
    CHECK(fp.worst < 0.006);
    CHECK(gain_lo > 1.0);
    CHECK(gain_hi < 1.001);
    // at the sweep's own phases (df = 0), over all pixels: measured 24.4 mm rms
    // after, 56.9 mm before; some steps come out worse than without calibration
    double after = 0, before = 0;
    for (const auto& s : fit.steps) {
        if (s.frequency_offset_hz != 0.0) continue;
        after += s.depth_rms_m * s.depth_rms_m / 8;
        before += s.uncalibrated_depth_rms_m * s.uncalibrated_depth_rms_m / 8;
    }
    MESSAGE("sweep depth rms at df = 0: before " << std::sqrt(before) * 1e3 << " mm, after "
                                                 << std::sqrt(after) * 1e3 << " mm");
    CHECK(std::sqrt(after) < 0.03);
    CHECK(std::sqrt(before) > 0.05);
}

TEST_CASE("paper method: static targets over 0.2 .. 4.8 m") {
    stats before, after, v_before, v_after;
    for (int i = 0; i <= 23; ++i) {
        const double d = 0.2 + 0.2 * i;
        const auto readings = render(
            the_rig(), [&](int, int) { return d; }, 0.0);
        const maps raw = reconstruct(readings, nullptr);
        const maps cal = reconstruct(readings, &the_fit());
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                before.add(depth_error(raw.depth(x, y), d));
                after.add(depth_error(cal.depth(x, y), d));
                v_before.add(raw.velocity(x, y));
                v_after.add(cal.velocity(x, y));
            }
    }
    MESSAGE("static depth error worst (rms): before "
            << before.worst * 1e3 << " mm (" << before.rms() * 1e3 << "), after "
            << after.worst * 1e3 << " mm (" << after.rms() * 1e3 << ")");
    MESSAGE("static velocity error worst (rms): before "
            << v_before.worst << " m/s (" << v_before.rms() << "), after " << v_after.worst
            << " m/s (" << v_after.rms() << ")");
    // measured: depth 122.1 mm worst (56.9 rms) before, 213.5 mm (38.1) after: the
    // polynomial lowers the rms and raises the worst error (see the test of depths
    // between the steps); velocity 1.11 m/s (1.00) before, 0.137 m/s (0.072) after
    CHECK(before.worst > 0.11);
    CHECK(after.rms() < 0.045);
    CHECK(after.worst < 0.25);
    CHECK(v_before.worst > 1.0);
    CHECK(v_after.worst < 0.18);
    CHECK(v_after.rms() < 0.09);
}

TEST_CASE("paper method: moving targets, -30 .. 30 m/s") {
    stats before, after;
    for (double v : {-30.0, -20.0, -10.0, -3.0, 3.0, 10.0, 20.0, 30.0})
        for (double d : {0.4, 1.7, 2.9, 4.1}) {
            const auto readings = render(
                the_rig(), [&](int x, int y) { return d + 0.01 * x + 0.007 * y; }, v);
            const maps raw = reconstruct(readings, nullptr);
            const maps cal = reconstruct(readings, &the_fit());
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    before.add(raw.velocity(x, y) - v);
                    after.add(cal.velocity(x, y) - v);
                }
        }
    MESSAGE("moving velocity error worst (rms): before " << before.worst << " m/s (" << before.rms()
                                                         << "), after " << after.worst << " m/s ("
                                                         << after.rms() << ")");
    // measured: 1.107 m/s (1.000 rms) before, 0.146 m/s (0.078) after. What remains is
    // the leak of the unmodulated light (ambient, the illumination's DC): it follows
    // the sensor's phase, which the sweep steps, not the target's, so the table
    // (a function of the measured phase) cannot hold it; without ambient and DC
    // the same sweep leaves 0.013 m/s
    CHECK(before.worst > 1.0);
    CHECK(after.worst < 0.19);
    CHECK(after.rms() < 0.1);
}

TEST_CASE("paper method: depths between the 8 phase steps") {
    // each pixel's own sweep phases are 2 w_g d_p / c + 2 pi s / 8: targets at
    // those phases and half-way between them
    const sensor_rig& r = the_rig();
    const double per_rad = plan.unambiguous_range_m() / two_pi;
    // each pixel's sampled measured phases span [lo, hi]; the rest of the turn,
    // across the wrap, is extrapolated by the polynomial
    std::vector<double> lo(W * H, two_pi), hi(W * H, 0.0);
    for (const auto& f : the_sweep()) {
        if (f.step.frequency_offset_hz != 0.0) continue;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const double m = homodyne_phase(f.values[m0](x, y), f.values[m90](x, y)).phase_rad;
                lo[r.at(x, y)] = std::min(lo[r.at(x, y)], m);
                hi[r.at(x, y)] = std::max(hi[r.at(x, y)], m);
            }
    }
    struct row {
        double frac, before, after, inside, gap;
    };
    // measured worst errors [mm]: before, after, after inside [lo, hi], after in the gap
    const row expected[] = {{0.0, 122.0, 57.6, 57.6, 1.4},
                            {0.25, 120.3, 355.4, 61.5, 355.4},
                            {0.5, 121.3, 215.9, 58.0, 215.9}};
    for (const row& e : expected) {
        stats before, after, inside, gap;
        for (int s = 0; s < 8; ++s) {
            auto depth = [&](int x, int y) {
                return r.sweep_depth_m[r.at(x, y)] + per_rad * two_pi * (s + e.frac) / 8;
            };
            const auto readings = render(r, depth, 0.0);
            const maps raw = reconstruct(readings, nullptr);
            const maps cal = reconstruct(readings, &the_fit());
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    before.add(depth_error(raw.depth(x, y), depth(x, y)));
                    const double err = depth_error(cal.depth(x, y), depth(x, y));
                    after.add(err);
                    const double m = wrap_phase(raw.depth(x, y) / per_rad);
                    (m >= lo[r.at(x, y)] && m <= hi[r.at(x, y)] ? inside : gap).add(err);
                }
        }
        MESSAGE("targets at " << e.frac << " of a phase step: depth error worst (rms) before "
                              << before.worst * 1e3 << " mm (" << before.rms() * 1e3 << "), after "
                              << after.worst * 1e3 << " mm (" << after.rms() * 1e3
                              << "); inside the sampled phases " << inside.worst * 1e3 << " mm ("
                              << inside.rms() * 1e3 << ", " << inside.n
                              << " targets), across the wrap " << gap.worst * 1e3 << " mm ("
                              << gap.rms() * 1e3 << ", " << gap.n << ")");
        CHECK(before.worst > 0.9 * e.before * 1e-3);
        CHECK(after.worst < 1.2 * e.after * 1e-3);
        CHECK(inside.worst < 1.2 * e.inside * 1e-3);
        CHECK(gap.worst < 1.2 * e.gap * 1e-3 + 1e-3);
        CHECK(inside.rms() < 0.7 * before.rms());
        // the known weakness: between the steps, across the wrap of the measured
        // phase, the polynomial extrapolates and does worse than no calibration
        if (e.frac > 0) CHECK(gap.worst > before.worst);
    }
}

TEST_CASE("paper method: 16 phase steps leave the polynomial's own limit") {
    // with 16 steps no gap is left for the polynomial to extrapolate across; what
    // remains is the wiggle a fifth-order polynomial cannot follow. Measured over
    // 0.2 .. 4.8 m: 49.8 mm worst (28.6 rms) after, 122.1 mm (56.9) before; 32
    // steps give the same (48.6 mm, 28.7)
    const auto sweep = the_rig().sweep(16);
    const paper_fit fit = fit_paper_calibration(sweep, the_rig().target_depth().view());
    stats before, after;
    for (int i = 0; i <= 23; ++i) {
        const double d = 0.2 + 0.2 * i;
        const auto readings = render(
            the_rig(), [&](int, int) { return d; }, 0.0);
        const maps raw = reconstruct(readings, nullptr);
        const maps cal = reconstruct(readings, &fit);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                before.add(depth_error(raw.depth(x, y), d));
                after.add(depth_error(cal.depth(x, y), d));
            }
    }
    MESSAGE("16 steps, static depth error worst (rms): before "
            << before.worst * 1e3 << " mm (" << before.rms() * 1e3 << "), after "
            << after.worst * 1e3 << " mm (" << after.rms() * 1e3 << ")");
    CHECK(after.worst < 0.06);
    CHECK(after.rms() < 0.035);
}

TEST_CASE("paper method: sweeps that cannot be fitted are refused") {
    const sensor_rig& r = the_rig();
    const auto depth = r.target_depth();
    auto refused = [&](const std::vector<sweep_frame>& sweep, const std::string& needle,
                       int degree = 5) {
        try {
            (void)fit_paper_calibration(sweep, depth.view(), degree);
        } catch (const calibration_error& e) {
            const std::string what = e.what();
            INFO(what);
            CHECK(what.find(needle) != std::string::npos);
            return;
        }
        FAIL("not refused");
    };
    const auto& full = the_sweep(); // 8 phase steps at df = 0, then +4 Hz, then -4 Hz
    auto pick = [&](int phase_steps, bool with_doppler) {
        std::vector<sweep_frame> out;
        for (std::size_t i = 0; i < full.size(); ++i)
            if (full[i].step.frequency_offset_hz != 0.0
                    ? with_doppler
                    : (i % 8) < static_cast<std::size_t>(phase_steps))
                out.push_back(full[i]);
        return out;
    };
    // 5 phase steps for a degree 5 polynomial
    refused(pick(5, true), "5 distinct phase offsets at zero frequency offset");
    // 2 phase steps are too few for any degree
    refused(pick(2, true), "needs at least 3", 1);
    // no frequency offset
    refused(pick(8, false), "no frame with a frequency offset");
    // frames of another size
    auto sweep = full;
    sweep[3].meta.width = 8;
    refused(sweep, "frame 3 is 8 x 12 pixels");
    sweep = full;
    sweep[5].values[2] = image_buffer<float>(W, H - 1);
    refused(sweep, "frame 5 subframe 2 values are 16 x 11");
    refused({}, "no frames");
    // a target depth map of another size
    try {
        (void)fit_paper_calibration(full, image_buffer<float>(W - 1, H).view());
        FAIL("not refused");
    } catch (const calibration_error& e) {
        CHECK(std::string(e.what()).find("target depth map is 15 x 12") != std::string::npos);
    }
}

TEST_CASE("paper method: the 3-subframe plan and the ratio estimator") {
    std::vector<sweep_frame> sweep;
    for (const auto& f : the_sweep())
        sweep.push_back(without_h90(f));
    const paper_fit fit = fit_paper_calibration(sweep, the_rig().target_depth().view());
    REQUIRE(fit.parameters.static_offsets.size() == 1);
    CHECK(fit.parameters.static_offsets[0].subframe == 0);
    // moving targets at depths away from the zero crossings of m0 (|cos phi| > 0.3
    // everywhere: the ratio h0 / m0 is usable)
    stats before, after;
    for (double v : {-30.0, -10.0, 3.0, 20.0})
        for (double d : {0.4, 1.7, 2.9, 4.1}) {
            const auto readings = render(
                the_rig(), [&](int x, int y) { return d + 0.01 * x + 0.007 * y; }, v);
            image_buffer<float> h(W, H), a0(W, H), a90(W, H);
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    const auto& r = readings[static_cast<std::size_t>(y * W + x)];
                    h(x, y) = static_cast<float>(r[h0]);
                    a0(x, y) = static_cast<float>(r[m0]);
                    a90(x, y) = static_cast<float>(r[m90]);
                }
            image_buffer<float> raw(W, H), cal(W, H);
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x)
                    raw(x, y) = static_cast<float>(velocity_of_ratio(plan, h(x, y) / a0(x, y)));
            apply_paper_static_offsets(fit.parameters, 0, h.view(), a0.view(), a90.view());
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x)
                    cal(x, y) = static_cast<float>(velocity_of_ratio(plan, h(x, y) / a0(x, y)));
            apply_paper_response(fit.parameters, plan.illumination_hz(), {}, cal.view());
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    const double phi = homodyne_phase(a0(x, y), a90(x, y)).phase_rad;
                    if (std::fabs(std::cos(phi)) <= 0.3) continue;
                    before.add(raw(x, y) - v);
                    after.add(cal(x, y) - v);
                }
        }
    MESSAGE("ratio plan, moving velocity error worst (rms): before "
            << before.worst << " m/s (" << before.rms() << "), after " << after.worst << " m/s ("
            << after.rms() << "), " << after.n << " targets");
    // measured: 1.061 m/s (1.000 rms) before, 0.154 m/s (0.084) after
    CHECK(before.worst > 0.9);
    CHECK(after.worst < 0.19);
    CHECK(after.rms() < 0.11);
}

TEST_CASE("paper method: valid masks, variances and uncalibrated pixels") {
    auto sweep = the_sweep();
    const double sigma = 50.0;
    for (auto& f : sweep) {
        f.valid.assign(4, image_buffer<std::uint8_t>(W, H, 1));
        f.variance.assign(4, image_buffer<float>(W, H, static_cast<float>(sigma * sigma)));
        f.valid[m90](3, 2) = 0; // pixel (3, 2) never valid
    }
    const paper_fit fit = fit_paper_calibration(sweep, the_rig().target_depth().view());
    CHECK(fit.residuals.pixels == static_cast<std::size_t>(W * H - 1));
    CHECK(std::isnan(fit.parameters.doppler_gain(3, 2)));
    CHECK(std::isnan(fit.fixed_pattern_rad(3, 2)));
    CHECK(std::isnan(fit.residuals.rms_map(3, 2)));
    // equal variances: the normalised RMS is the phasor error over sigma
    CHECK(fit.residuals.normalised_rms ==
          doctest::Approx(fit.residuals.rms_e / sigma).epsilon(1e-6));
    image_buffer<float> depth(W, H, 1.0f), velocity(W, H, 2.0f);
    depth(0, 0) = std::numeric_limits<float>::quiet_NaN();
    apply_paper_response(fit.parameters, plan.illumination_hz(), depth.view(), velocity.view());
    CHECK(std::isnan(depth(0, 0)));
    CHECK(std::isnan(depth(3, 2)));
    CHECK(std::isnan(velocity(3, 2)));
    CHECK(std::isfinite(depth(1, 0)));
    CHECK(velocity(1, 0) == doctest::Approx(2.0 * fit.parameters.doppler_gain(1, 0)));
    // a depth in the second ambiguity interval stays in it
    image_buffer<float> far(W, H, static_cast<float>(1.0 + plan.unambiguous_range_m()));
    apply_paper_response(fit.parameters, plan.illumination_hz(), far.view(), {});
    CHECK(far(1, 0) >= plan.unambiguous_range_m());
    CHECK(far(1, 0) == doctest::Approx(depth(1, 0) + plan.unambiguous_range_m()).epsilon(1e-6));
    // no table for a subframe that is not heterodyne
    image_buffer<float> h(W, H);
    CHECK_THROWS_AS(apply_paper_static_offsets(fit.parameters, m0, h.view(), h.view(), h.view()),
                    calibration_error);
    image_buffer<float> small(W - 1, H);
    CHECK_THROWS_AS(apply_paper_response(fit.parameters, plan.illumination_hz(), small.view(), {}),
                    calibration_error);
}
