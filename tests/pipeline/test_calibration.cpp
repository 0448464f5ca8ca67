// Calibration end to end through dtof::calibrate and dtof::reconstruct, on
// captures rendered here with the exact forward model of a rig whose signals
// carry harmonics up to the 5th that meta.json does not mention, an exposure
// of T (1 + 3e-4), a per-pixel modulation delay up to 0.1 rad and per-pixel
// gain; three sequential subframes (the paper's capture). Errors are measured
// against the geometry of the rendered targets.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <doctest/doctest.h>

#include <dtof/pipeline/calibrate.hpp>
#include <dtof/pipeline/reconstruct.hpp>

namespace {

using namespace dtof;

struct hidden_rig {
    harmonic_series light{{{1.0, 0.0}, {0.04, 0.3}, {0.2, pi}, {0.0, 0.0}, {0.08, 0.0}}, 1.0};
    harmonic_series sensor{{{1.0, 0.0}, {0.03, 0.4}, {0.15, pi}, {0.02, 1.0}, {0.05, 0.0}}, 0.0};
    double eps = 3e-4;
    int width = 12, height = 9;
    double focal_px = 12.0;
    std::vector<double> delay_rad, gain;
    hidden_rig() {
        std::uint64_t s = 12345;
        auto uniform = [&](double lo, double hi) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            return lo + (hi - lo) * static_cast<double>(s >> 11) * 0x1.0p-53;
        };
        for (int i = 0; i < width * height; ++i) {
            delay_rad.push_back(uniform(-0.1, 0.1));
            gain.push_back(uniform(0.9, 1.1));
        }
    }
    double ray(int x, int y) const {
        const double u = (x + 0.5 - 0.5 * width) / focal_px,
                     v = (y + 0.5 - 0.5 * height) / focal_px;
        return std::sqrt(1.0 + u * u + v * v);
    }
};

capture_meta programmed(const hidden_rig& r, bool quadrature) {
    capture_meta m;
    m.width = r.width;
    m.height = r.height;
    m.exposure_s = 1.5e-3;
    m.illumination_hz = 30e6;
    const double fh = 30e6 + 1.0 / m.exposure_s;
    // sequential timing: one exposure slot every 3 ms
    if (quadrature)
        m.subframes = {{fh, 0.0, 0.0, 0},
                       {30e6, 0.0, 3e-3, 1},
                       {fh, pi / 2, 6e-3, 2},
                       {30e6, pi / 2, 9e-3, 3}};
    else
        m.subframes = {{fh, 0.0, 0.0, 0}, {30e6, 0.0, 3e-3, 1}, {30e6, pi / 2, 6e-3, 2}};
    m.reference_time_s = quadrature ? 5.25e-3 : 3.75e-3;
    m.read_noise_e = 30.0;
    m.adc_step_e = 1.0;
    m.intensity = "intensity.npy";
    return m;
}

/// A fronto-parallel plate at z [m] moving at v [m/s] towards the camera.
/// With `noise`, A - B gets Gaussian noise of its shot and read noise.
capture render(const hidden_rig& r, const capture_meta& meta, double z, double v,
               double tilt_m_per_px = 0.0, std::mt19937_64* noise = nullptr,
               double electrons_per_unit = 1e9) {
    const measurement_model<harmonic_series, harmonic_series> model{
        meta.illumination_hz, meta.exposure_s * (1.0 + r.eps), r.sensor, r.light,
        electrons_per_unit};
    std::normal_distribution<double> normal;
    capture c;
    c.meta = meta;
    const int J = static_cast<int>(meta.subframes.size());
    c.raw = raw_planes{J, r.height, r.width,
                       std::vector<float>(static_cast<std::size_t>(J * r.width * r.height))};
    c.intensity = c.raw;
    for (int j = 0; j < J; ++j) {
        const subframe& s = meta.subframes[static_cast<std::size_t>(j)];
        for (int y = 0; y < r.height; ++y)
            for (int x = 0; x < r.width; ++x) {
                const std::size_t i = static_cast<std::size_t>(y * r.width + x);
                const double d = (z + tilt_m_per_px * (x + 0.5 - 0.5 * r.width)) * r.ray(x, y),
                             vr = v;
                const exposure_window w{s.sensor_frequency_hz, s.phase_rad + r.delay_rad[i],
                                        s.start_s, model.exposure_s};
                const auto b =
                    model.buckets(w, received_light::colocated(r.gain[i] / (d * d), 0.0, d, vr,
                                                               meta.reference_time_s));
                const double sd =
                    noise ? std::sqrt(b.sum() + 2.0 * *meta.read_noise_e * *meta.read_noise_e)
                          : 0.0;
                c.raw.plane(j)[i] =
                    static_cast<float>(b.difference() + (noise ? sd * normal(*noise) : 0.0));
                c.intensity.plane(j)[i] = static_cast<float>(b.sum());
            }
    }
    return c;
}

struct errors {
    double depth_m = 0, velocity_mps = 0;
    std::size_t valid = 0;
};

errors worst(const reconstruction& out, const hidden_rig& r, double z, double v, double t_ref) {
    errors e;
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x) {
            const std::size_t i = static_cast<std::size_t>(y * r.width + x);
            if (out.reason.pixels[i] != pixel_reason::ok) continue;
            ++e.valid;
            const double d = z * r.ray(x, y), range = speed_of_light / 60e6;
            (void)t_ref;
            const double de = out.depth_m.pixels[i] - d;
            e.depth_m = std::max(e.depth_m, std::fabs(de - range * std::nearbyint(de / range)));
            e.velocity_mps = std::max(e.velocity_mps, std::fabs(out.velocity_mps.pixels[i] - v));
        }
    return e;
}

struct outcome {
    int judged = 0, sparse = 0;
    double raw_depth = 0, raw_velocity = 0, depth = 0, velocity = 0;
    double sweep_depth = 0, sweep_velocity = 0; ///< worst per-step RMS on the sweep itself
};

/// Calibrates on a sweep (8 phase steps x {0, +4, -4} Hz) of a static plate at
/// 1.25 m on the axis, tilted by `tilt` metres per pixel column, then measures
/// moving plates over 0.2 - 4.8 m and -30 .. 30 m/s with and without it.
outcome run(bool quadrature, double tilt, calibration_method method) {
    const hidden_rig r;
    const capture_meta meta = programmed(r, quadrature);
    std::vector<capture> sweep;
    for (double df : {0.0, 4.0, -4.0})
        for (int k = 0; k < 8; ++k) {
            capture_meta m = meta;
            for (auto& s : m.subframes) {
                s.sensor_frequency_hz += df;
                s.phase_rad = std::fmod(s.phase_rad + two_pi * k / 8, two_pi);
            }
            sweep.push_back(render(r, m, 1.25, 0.0, tilt));
        }
    image_buffer<float> target(r.width, r.height);
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x)
            target(x, y) =
                static_cast<float>((1.25 + tilt * (x + 0.5 - 0.5 * r.width)) * r.ray(x, y));
    calibrate_options co;
    co.threads = 1;
    co.method = method;
    const calibration cal = calibrate(sweep, target.view(), co);
    REQUIRE(cal.steps.size() == 24);
    outcome o;
    for (const auto& st : cal.steps) {
        if (std::isfinite(st.depth_rms_m)) o.sweep_depth = std::max(o.sweep_depth, st.depth_rms_m);
        if (std::isfinite(st.velocity_rms_mps))
            o.sweep_velocity = std::max(o.sweep_velocity, st.velocity_rms_mps);
    }
    for (double z : {0.2, 1.3, 2.4, 3.6, 4.8})
        for (double v : {-30.0, 0.0, 30.0}) {
            const capture c = render(r, meta, z, v);
            reconstruct_options ro;
            ro.threads = 1;
            const reconstruction plain = reconstruct(c, ro);
            ro.calibration = &cal;
            const reconstruction fixed = reconstruct(c, ro);
            const errors before = worst(plain, r, z, v, meta.reference_time_s);
            const errors after = worst(fixed, r, z, v, meta.reference_time_s);
            MESSAGE(std::string(quadrature ? "quadrature" : "three")
                    << ", tilt " << tilt << ", " << std::string(to_string(method)) << ": z " << z
                    << " m, v " << v << " m/s: valid " << after.valid << " of "
                    << r.width * r.height << " (uncalibrated " << before.valid
                    << "), worst depth error " << before.depth_m << " -> " << after.depth_m
                    << " m, worst velocity error " << before.velocity_mps << " -> "
                    << after.velocity_mps << " m/s");
            // Three sequential subframes determine the three unknowns exactly: the
            // pixels of some scenes are ambiguous, with or without a calibration.
            if (2 * after.valid < static_cast<std::size_t>(r.width * r.height)) {
                ++o.sparse;
                continue;
            }
            ++o.judged;
            o.depth = std::max(o.depth, after.depth_m);
            o.velocity = std::max(o.velocity, after.velocity_mps - 0.002 * std::fabs(v));
            o.raw_depth = std::max(o.raw_depth, before.depth_m);
            o.raw_velocity = std::max(o.raw_velocity, before.velocity_mps);
        }
    MESSAGE(std::string(quadrature ? "quadrature" : "three")
            << ", tilt " << tilt << ", " << std::string(to_string(method)) << ": " << o.judged
            << " scenes with most pixels valid (" << o.sparse
            << " mostly ambiguous); worst uncalibrated depth " << o.raw_depth << " m, velocity "
            << o.raw_velocity << " m/s; calibrated depth " << o.depth
            << " m, velocity beyond 0.2 % |v| " << o.velocity << " m/s; on the sweep: depth "
            << o.sweep_depth << " m, velocity " << o.sweep_velocity << " m/s (RMS per step)");
    return o;
}

} // namespace

TEST_CASE("the rig model calibrates depth to 1 mm and velocity to 0.02 m/s + 0.2 % |v|") {
    // A plate tilted over the view (0.3 - 2.2 m): the target's range of distances is
    // what separates the exposure's error from the reference's leak of constant light.
    for (bool quadrature : {true, false}) {
        const outcome o = run(quadrature, 0.16, calibration_method::rig_model);
        CHECK(o.judged >= (quadrature ? 13 : 5));
        CHECK(o.raw_depth > 0.05);
        CHECK(o.raw_velocity > 0.5);
        CHECK(o.depth <= 1e-3);
        // Measured 0.010 m/s (quadrature) and 0.012 m/s (three subframes); what is
        // left is what the rig model cannot describe, the waveforms' cross terms
        // (~4e-6 of the signal each) in the static offset.
        CHECK(o.velocity <= 0.02);
    }
}

TEST_CASE("a target at one distance leaves the rig model a velocity bias") {
    // A plate at one distance cannot tell the exposure's error from the
    // reference's leak, which predict differently at other distances.
    const outcome o = run(true, 0.0, calibration_method::rig_model);
    CHECK(o.depth <= 1e-3);
    CHECK(o.velocity > 0.02);
    CHECK(o.velocity <= 0.1);
}

TEST_CASE("the paper's calibration: per-pixel polynomial, static tables, Doppler gain") {
    const outcome o = run(true, 0.12, calibration_method::paper);
    CHECK(o.judged >= 10);
    // what it measured is recorded in docs/calibration.md, "The paper's method"
    CHECK(o.velocity < o.raw_velocity);
}

namespace {

/// A sweep of `repeats` x 8 phase steps x {0, +4, -4} Hz of the tilted plate with
/// noise, about 1e5 electrons of A + B per pixel.
std::vector<capture> noisy_sweep(const hidden_rig& r, const capture_meta& meta, int repeats,
                                 std::uint64_t seed, double speed_mps = 0.0) {
    std::mt19937_64 rng(seed);
    std::vector<capture> sweep;
    for (int rep = 0; rep < repeats; ++rep)
        for (double df : {0.0, 4.0, -4.0})
            for (int k = 0; k < 8; ++k) {
                capture_meta m = meta;
                for (auto& s : m.subframes) {
                    s.sensor_frequency_hz += df;
                    s.phase_rad = std::fmod(s.phase_rad + two_pi * k / 8, two_pi);
                }
                sweep.push_back(render(r, m, 1.25, speed_mps, 0.16, &rng, 6e7));
            }
    return sweep;
}

image_buffer<float> tilted_target(const hidden_rig& r) {
    image_buffer<float> target(r.width, r.height);
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x)
            target(x, y) =
                static_cast<float>((1.25 + 0.16 * (x + 0.5 - 0.5 * r.width)) * r.ray(x, y));
    return target;
}

struct rms_errors {
    double depth_m = 0, velocity_mps = 0;
};

/// RMS over the valid pixels of a noise-free capture: what the calibration gets wrong.
rms_errors rms(const reconstruction& out, const hidden_rig& r, double z, double v) {
    double sd = 0, sv = 0;
    int n = 0;
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x) {
            const std::size_t i = static_cast<std::size_t>(y * r.width + x);
            if (out.reason.pixels[i] != pixel_reason::ok) continue;
            sd += std::pow(out.depth_m.pixels[i] - z * r.ray(x, y), 2);
            sv += std::pow(out.velocity_mps.pixels[i] - v, 2);
            ++n;
        }
    return {n ? std::sqrt(sd / n) : 1e9, n ? std::sqrt(sv / n) : 1e9};
}

} // namespace

TEST_CASE("with noise, the calibration's error shrinks as the sweep gets longer") {
    const hidden_rig r;
    const capture_meta meta = programmed(r, true);
    const image_buffer<float> target = tilted_target(r);
    // a different scene: a plate at 3.1 m approaching at 12 m/s, noise-free
    const capture scene = render(r, meta, 3.1, 12.0, 0.0, nullptr, 6e7);
    reconstruct_options ro;
    ro.threads = 1;
    const rms_errors raw = rms(reconstruct(scene, ro), r, 3.1, 12.0);
    std::vector<rms_errors> curve;
    for (int repeats : {1, 4}) {
        const auto sweep = noisy_sweep(r, meta, repeats, 100 + static_cast<std::uint64_t>(repeats));
        calibrate_options co;
        co.threads = 1;
        co.step_residuals = false;
        const calibration cal = calibrate(sweep, target.view(), co);
        ro.calibration = &cal;
        const rms_errors e = rms(reconstruct(scene, ro), r, 3.1, 12.0);
        MESSAGE(24 * repeats << " sweep captures at ~1e5 electrons: normalised residual "
                             << cal.residuals.normalised_rms << "; on an independent scene "
                             << "depth RMS " << e.depth_m << " m, velocity RMS " << e.velocity_mps
                             << " m/s (uncalibrated " << raw.depth_m << " m, " << raw.velocity_mps
                             << " m/s)");
        CHECK(cal.residuals.normalised_rms < 1.2);
        // Measured at 24 / 96 captures: depth 1.9 / 0.8 mm, velocity 0.36 / 0.20 m/s.
        // The velocity's part is the static heterodyne offset, known to
        // sigma(h / |M|) ~ 6e-3 / sqrt(readings): 108 pixels give ~2600 heterodyne
        // readings per 24 captures; a 160 x 120 sensor would give 180 times more.
        CHECK(e.depth_m < 0.1 * raw.depth_m);
        CHECK(e.velocity_mps < 0.6 * raw.velocity_mps);
        curve.push_back(e);
    }
    // four times the captures: half the error expected
    CHECK(curve[1].depth_m < 0.75 * curve[0].depth_m);
    CHECK(curve[1].velocity_mps < 0.75 * curve[0].velocity_mps);
}

TEST_CASE("a sweep of a moving target is refused") {
    const hidden_rig r;
    const capture_meta meta = programmed(r, true);
    // 20 m/s: a heterodyne reading of ~3e-3 of the homodyne, ten noise sigmas
    const auto sweep = noisy_sweep(r, meta, 1, 7, 20.0);
    calibrate_options co;
    co.threads = 1;
    co.step_residuals = false;
    const image_buffer<float> target = tilted_target(r);
    CHECK_THROWS_WITH_AS(calibrate(sweep, target.view(), co), doctest::Contains("the target moved"),
                         calibration_error);
}
