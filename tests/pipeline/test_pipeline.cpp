// dtof::reconstruct on noisy captures of every built-in layout, with the
// intensity planes (A + B) and without them (what most cameras deliver: the
// noise is then estimated from the data). Checked against the simulator's
// truth: the valid fraction, the spread of (estimate - truth) / sigma (the
// sigma maps must be honest), and the velocity RMSE over each flat region
// against a Cramer-Rao bound computed here from the expected bucket contents
// of a noise-free render (not from the pipeline's noise model).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <filesystem>

#include "../../examples/mosaic2x2.hpp"
#include "dtof/estimate/crlb.hpp"
#include "dtof/estimate/phase.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "dtof/sim/sim.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

constexpr int W = 96, H = 72;

struct setup {
    device dev;
    capture_meta meta;
    scene sc;
};

/// A plate approaching at 2 m/s in front of a static wall, bright enough that
/// the per-pixel velocity sigma is a few m/s (2e7 electrons per exposure from
/// white at 1 m; a 16-bit ADC over a 4e7-electron well keeps quantisation small).
setup bright_target(const std::string& layout, bool simultaneous = false,
                    plan_kind kind = plan_kind::quadrature) {
    auto p = pmd19k();
    p.camera.width = W;
    p.camera.height = H;
    p.camera.intrinsics = {84.0, (W - 1) / 2.0, (H - 1) / 2.0};
    p.sensor.adc_bits = 16;
    set_full_well(p.sensor, 4e7);
    set_light_electrons(p.light, p.sensor, 2e7, p.exposure_s);
    const auto plan = make_plan(p.frequency_hz, p.exposure_s);
    meta_request r;
    r.plan = plan;
    r.subframes = kind;
    r.layout = layout;
    r.width = W;
    r.height = H;
    r.camera = p.camera.intrinsics;
    r.timing.simultaneous = simultaneous;
    return {{p.camera, p.sensor, p.light}, make_meta(r), make_scene("target")};
}

struct region_result {
    std::size_t pixels = 0;
    double rmse = 0, crlb = 0; ///< [m/s]: sqrt of the mean squared error / bound
    double depth_z2 = 0;       ///< mean squared depth z-score
};

struct run_result {
    double valid_fraction = 0;
    double z_std = 0, beyond_4 = 0; ///< velocity
    double depth_z_std = 0;         ///< depth, every valid pixel (edges included)
    region_result plate, wall;
    noise_source source{};
};

/// What the capture keeps of a real camera's output.
enum class keeps { intensity, noise_keys_only, nothing };

run_result run(const std::string& layout, keeps kept, std::uint64_t seed, bool simultaneous = false,
               plan_kind kind = plan_kind::quadrature,
               estimator_kind expected_estimator = estimator_kind::fit) {
    const bool with_intensity = kept == keeps::intensity;
    const auto s = bright_target(layout, simultaneous, kind);
    const any_layout lay = layout_of(s.meta);
    render_options quiet;
    quiet.noise = false;
    quiet.supersampling = 1;
    render_options noisy = quiet;
    noisy.noise = true;
    noisy.seed = seed;
    const auto expected = render(s.sc, s.dev, s.meta, lay, quiet);
    auto measured = render(s.sc, s.dev, s.meta, lay, noisy);
    if (!with_intensity) {
        measured.cap.intensity = raw_planes{};
        measured.cap.meta.intensity.reset();
    }
    if (kept == keeps::nothing) { // no A + B and no noise description at all
        measured.cap.meta.read_noise_e.reset();
        measured.cap.meta.adc_step_e.reset();
        measured.cap.meta.dark_current_e_per_s.reset();
    }
    reconstruct_options o;
    o.threads = 2;
    const reconstruction rec = dtof::reconstruct(measured.cap, o);
    REQUIRE(rec.used == expected_estimator);
    run_result out;
    out.source = rec.noise.source;

    // The bound at the truth, for the demultiplexed measurements: per subframe the
    // expected A + B of the noise-free render plus the read and ADC terms, times the
    // layout's interpolation scale.
    const auto& meta = measured.cap.meta;
    const auto fplan = make_plan(meta.illumination_hz, meta.exposure_s);
    const measurement_model<> model = sinusoidal_model(fplan);
    std::vector<exposure_window> windows;
    for (const auto& sf : meta.subframes)
        windows.push_back(model.window(sf.sensor_frequency_hz, sf.phase_rad, sf.start_s));
    const pixel_model<sinusoid, sinusoid> pm(model, windows, meta.reference_time_s);
    const double q = s.dev.sensor.gain_e_per_dn, read = s.dev.sensor.read_noise_e;
    const std::size_t n = std::size_t(W) * H, nsub = meta.subframes.size();
    std::vector<std::vector<float>> sum(nsub), scale(nsub);
    for (std::size_t j = 0; j < nsub; ++j) {
        std::vector<float> value(n);
        std::vector<std::uint8_t> ok(n);
        sum[j].resize(n);
        scale[j].resize(n);
        lay.demultiplex(meta, expected.cap.intensity, int(j),
                        image_view<float>(sum[j].data(), W, H),
                        image_view<std::uint8_t>(ok.data(), W, H));
        lay.demultiplex(meta, measured.cap.raw, int(j), image_view<float>(value.data(), W, H),
                        image_view<std::uint8_t>(ok.data(), W, H),
                        image_view<float>(scale[j].data(), W, H));
    }

    const auto& truth = measured.truth;
    std::size_t surface = 0, valid = 0, nz = 0, far = 0, nzd = 0;
    double zz = 0, zzd = 0;
    for (int y = 2; y < H - 2; ++y)
        for (int x = 2; x < W - 2; ++x) {
            const std::size_t i = std::size_t(y) * W + x;
            if (!std::isfinite(truth.velocity_mps[i])) continue;
            ++surface;
            if (rec.reason[i] != pixel_reason::ok) continue;
            ++valid;
            const double e = rec.velocity_mps[i] - truth.velocity_mps[i];
            const double z = e / rec.velocity_sigma_mps[i];
            zz += z * z;
            ++nz;
            if (std::fabs(z) > 4) ++far;
            const double ed = rec.depth_m[i] - truth.depth_m[i];
            zzd += ed * ed / (rec.depth_sigma_m[i] * rec.depth_sigma_m[i]);
            ++nzd;
            // flat regions away from the plate's edges: the truth's neighbours agree
            bool flat = true;
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) {
                    const std::size_t k = std::size_t(y + dy) * W + x + dx;
                    flat = flat && std::isfinite(truth.depth_m[k]) &&
                           std::fabs(truth.depth_m[k] - truth.depth_m[i]) < 0.1;
                }
            if (!flat) continue;
            std::vector<double> sigma(nsub);
            for (std::size_t j = 0; j < nsub; ++j)
                sigma[j] =
                    std::sqrt((sum[j][i] + 2 * read * read + 2 * q * q / 12.0) * scale[j][i]);
            const pixel_parameters p{truth.amplitude[i], phase_of_depth(fplan, truth.depth_m[i]),
                                     fplan.doppler_shift_per_mps() * truth.velocity_mps[i]};
            const double bound =
                cramer_rao_bound(pm, p, std::span<const double>(sigma)).velocity_mps;
            auto& region = truth.depth_m[i] < 2.5 ? out.plate : out.wall;
            ++region.pixels;
            region.rmse += e * e;
            region.crlb += bound * bound;
            region.depth_z2 += ed * ed / (rec.depth_sigma_m[i] * rec.depth_sigma_m[i]);
        }
    for (auto* r : {&out.plate, &out.wall}) {
        REQUIRE(r->pixels > 100);
        r->rmse = std::sqrt(r->rmse / r->pixels);
        r->crlb = std::sqrt(r->crlb / r->pixels);
        r->depth_z2 = std::sqrt(r->depth_z2 / r->pixels);
    }
    out.valid_fraction = double(valid) / double(surface);
    out.z_std = std::sqrt(zz / nz);
    out.beyond_4 = double(far) / double(nz);
    out.depth_z_std = std::sqrt(zzd / nzd);
    return out;
}

} // namespace

TEST_CASE("noisy captures of every layout, with and without intensity planes, against the truth") {
    // staggered subframes: only the model fit is exact
    // and a layout the program registers: the 2x2 mosaic of examples/mosaic2x2.hpp
    layout_registry::global().add<mosaic2x2>(mosaic2x2{}, true);
    for (const std::string layout : {"sequential", "checkerboard", "dual_sensor", "mosaic2x2"})
        for (keeps kept : {keeps::intensity, keeps::noise_keys_only, keeps::nothing}) {
            const bool with_intensity = kept == keeps::intensity;
            CAPTURE(layout);
            CAPTURE(int(kept));
            // the mosaic exposes all four subframes at once: the closed form is exact
            const auto r =
                run(layout, kept, 11, false, plan_kind::quadrature,
                    layout == "mosaic2x2" ? estimator_kind::quadrature : estimator_kind::fit);
            MESSAGE(
                layout << std::string(with_intensity           ? " with intensity"
                                      : kept == keeps::nothing ? " without intensity or noise keys"
                                                               : " without intensity")
                       << ": valid " << 100 * r.valid_fraction << " %, std(z) velocity " << r.z_std
                       << " depth " << r.depth_z_std << ", |z| > 4: " << 100 * r.beyond_4
                       << " %; plate RMSE " << r.plate.rmse << " / CRLB " << r.plate.crlb << " = "
                       << r.plate.rmse / r.plate.crlb << " (" << r.plate.pixels << " px), wall "
                       << r.wall.rmse << " / " << r.wall.crlb << " = " << r.wall.rmse / r.wall.crlb
                       << " (" << r.wall.pixels << " px); depth std(z) plate " << r.plate.depth_z2
                       << " wall " << r.wall.depth_z2);
            CHECK(r.source == (with_intensity ? noise_source::intensity : noise_source::estimated));
            CHECK(r.valid_fraction >= 0.99);
            CHECK(r.z_std >= 0.9);
            CHECK(r.z_std <= 1.1);
            CHECK(r.beyond_4 < 0.005);
            // The static, plain wall: velocity RMSE at the bound, depth sigma honest.
            CHECK(r.wall.rmse / r.wall.crlb >= 0.9);
            CHECK(r.wall.rmse / r.wall.crlb <= 1.15);
            CHECK(r.wall.depth_z2 >= 0.9);
            CHECK(r.wall.depth_z2 <= 1.1);
            // The textured plate approaching at 2 m/s: its checker texture moves between
            // the staggered subframes and is interpolated across by the checkerboard's
            // guided interpolation, which then does better than the per-sample bound
            // (measured 0.86); its depth errors carry that texture (std(z) 1.2 to 4.5).
            const bool interpolating = layout == "checkerboard" || layout == "mosaic2x2";
            CHECK(r.plate.rmse / r.plate.crlb >= (interpolating ? 0.8 : 0.9));
            CHECK(r.plate.rmse / r.plate.crlb <= 1.15);
            // the mosaic's bilinear interpolation over its spacing-2 lattice carries the
            // texture further (measured 7.1)
            CHECK(r.plate.depth_z2 < (layout == "mosaic2x2" ? 10.0 : 5.0));
        }
}

/// What a real camera writes: A - B as uint16 DN with gain and offset, its noise
/// description, no A + B and no simulator keys; written to `dir` and read back.
/// `clip` sets a 3 x 3 patch of the second plane to the ADC's top code.
capture camera_capture(const setup& s, const std::filesystem::path& dir, bool clip,
                       simulation* out = nullptr) {
    const any_layout lay = layout_of(s.meta);
    render_options noisy;
    noisy.supersampling = 1;
    noisy.seed = 5;
    noisy.intensity = false;
    const auto sim = render(s.sc, s.dev, s.meta, lay, noisy);
    capture_meta m = sim.cap.meta;
    const double gain = s.dev.sensor.gain_e_per_dn, offset = 32768.0;
    m.gain_e_per_dn = gain;
    m.offset_dn = offset;
    std::vector<std::uint16_t> dn;
    for (float e : sim.cap.raw.pixels) {
        const double code = std::nearbyint(e / gain + offset);
        REQUIRE(code >= 0.0);
        REQUIRE(code <= 65535.0);
        dn.push_back(static_cast<std::uint16_t>(code));
    }
    const std::size_t plane = std::size_t(W) * H;
    if (clip)
        for (int y = 30; y < 33; ++y)
            for (int x = 40; x < 43; ++x)
                dn[plane + std::size_t(y) * W + x] = 65535;
    std::filesystem::remove_all(dir);
    io::write_capture_dn(dir, m, sim.cap.raw.planes, dn);
    capture cap = io::read_capture(dir);
    CHECK(cap.intensity.pixels.empty());
    CHECK(cap.raw_dn == dn);
    if (out) *out = sim;
    return cap;
}

TEST_CASE("a camera's capture: uint16 digital numbers, no intensity, through the folder") {
    const auto s = bright_target("sequential");
    const auto dir = std::filesystem::temp_directory_path() / "dtof_test_pipeline_dn";
    simulation sim;
    const capture cap = camera_capture(s, dir, true, &sim);
    reconstruct_options o;
    o.threads = 2;
    const auto rec = dtof::reconstruct(cap, o);
    CHECK(rec.noise.source == noise_source::estimated);
    const auto c = compare(rec, sim.truth);
    MESSAGE("uint16, no intensity: valid " << 100 * c.valid_fraction() << " %, velocity RMSE "
                                           << c.velocity.rmse << " m/s, std(z) "
                                           << c.velocity.z_std);
    CHECK(c.valid_fraction() >= 0.99);
    CHECK(c.velocity.z_std >= 0.9);
    CHECK(c.velocity.z_std <= 1.1);
    CHECK(rec.counts[std::size_t(pixel_reason::saturated)] == 9);
    CHECK(rec.reason[std::size_t(31) * W + 41] == pixel_reason::saturated);
    std::filesystem::remove_all(dir);
}

TEST_CASE("the model fit on a camera's capture: its tables give the reference's result") {
    // The paper's 3-subframe plan one after another (about half the pixels are
    // ambiguous), uint16 without A + B: every pixel's reason the same, the
    // values and sigmas to the tables' accuracy; and the same on 1 and 2 threads.
    const auto s = bright_target("sequential", false, plan_kind::three);
    const auto dir = std::filesystem::temp_directory_path() / "dtof_test_pipeline_fit";
    const capture cap = camera_capture(s, dir, false);
    reconstruct_options o;
    o.threads = 1;
    const auto fast = dtof::reconstruct(cap, o);
    o.threads = 2;
    const auto fast2 = dtof::reconstruct(cap, o);
    o.reference_fit = true;
    const auto ref = dtof::reconstruct(cap, o);
    REQUIRE(fast.used == estimator_kind::fit);
    CHECK(fast.reason.pixels == ref.reason.pixels);
    CHECK(fast.reason.pixels == fast2.reason.pixels);
    // bit for bit (NaN where invalid)
    CHECK(std::memcmp(fast.velocity_mps.pixels.data(), fast2.velocity_mps.pixels.data(),
                      fast.velocity_mps.pixels.size() * sizeof(float)) == 0);
    double dv = 0, dd = 0, ds = 0;
    for (std::size_t i = 0; i < fast.reason.pixels.size(); ++i) {
        if (fast.reason.pixels[i] != pixel_reason::ok || ref.reason.pixels[i] != pixel_reason::ok)
            continue;
        dv = std::max(dv,
                      double(std::fabs(fast.velocity_mps.pixels[i] - ref.velocity_mps.pixels[i])));
        double e = std::fabs(fast.depth_m.pixels[i] - ref.depth_m.pixels[i]);
        dd = std::max(dd, std::min(e, 5.0 - e));
        ds = std::max(
            ds, double(std::fabs(
                    fast.velocity_sigma_mps.pixels[i] / ref.velocity_sigma_mps.pixels[i] - 1.0f)));
    }
    MESSAGE("tables against the reference: "
            << fast.counts[0] << " ok, " << fast.counts[std::size_t(pixel_reason::ambiguous)]
            << " ambiguous; worst " << dv << " m/s, " << dd << " m, sigma " << ds << " relative");
    CHECK(fast.counts[std::size_t(pixel_reason::ambiguous)] > 0);
    CHECK(dv < 1e-3);
    CHECK(dd < 1e-5);
    CHECK(ds < 1e-5);
    std::filesystem::remove_all(dir);
}

TEST_CASE("default pmd19k light: removing the intensity planes costs at most 5 % of valid pixels") {
    auto p = pmd19k();
    p.camera.width = W;
    p.camera.height = H;
    p.camera.intrinsics = {84.0, (W - 1) / 2.0, (H - 1) / 2.0};
    meta_request r;
    r.plan = make_plan(p.frequency_hz, p.exposure_s);
    r.subframes = plan_kind::quadrature;
    r.width = W;
    r.height = H;
    r.camera = p.camera.intrinsics;
    const auto meta = make_meta(r);
    render_options noisy;
    noisy.supersampling = 1;
    noisy.seed = 3;
    const device dev{p.camera, p.sensor, p.light};
    const auto with = render(make_scene("target"), dev, meta, sequential{}, noisy);
    capture without = with.cap;
    without.intensity = raw_planes{};
    without.meta.intensity.reset();
    reconstruct_options o;
    o.threads = 2;
    const auto a = dtof::reconstruct(with.cap, o);
    const auto b = dtof::reconstruct(without, o);
    MESSAGE("valid with intensity " << a.valid() << ", without " << b.valid() << " of "
                                    << a.pixels());
    CHECK(a.noise.source == noise_source::intensity);
    CHECK(b.noise.source == noise_source::estimated);
    CHECK(double(b.valid()) >= 0.95 * double(a.valid()));
    CHECK(a.valid() > a.pixels() / 2);
}

TEST_CASE("noise fields: bad values are errors naming the key, a noise-free capture is exact") {
    io::problem_list p("meta.json", false);
    auto doc = nlohmann::json::parse(R"({"format": "dtof-capture", "version": 1, "width": 4,
        "height": 2, "exposure_s": 0.0015, "illumination": {"frequency_hz": 3e7},
        "layout": "sequential", "reference_time_s": 0, "raw": "raw.npy",
        "subframes": [{"sensor_frequency_hz": 3e7, "phase_rad": 0, "start_s": 0, "plane": 0}]})");
    CHECK_NOTHROW(io::parse_capture_meta(doc, p));
    for (const char* key : {"read_noise_e", "adc_step_e", "dark_current_e_per_s", "full_well_e"}) {
        auto bad = doc;
        bad[key] = -1.0;
        CAPTURE(key);
        try {
            io::parse_capture_meta(bad, p);
            FAIL("accepted a negative " << key);
        } catch (const io_error& e) {
            CHECK(std::string(e.what()).find(std::string("\"") + key + "\"") != std::string::npos);
        }
    }
    auto bad = doc;
    bad["saturation_dn"] = 70000;
    CHECK_THROWS_WITH_AS(io::parse_capture_meta(bad, p), doctest::Contains("\"saturation_dn\""),
                         io_error);
    bad = doc;
    bad["noise_free"] = "yes";
    CHECK_THROWS_WITH_AS(io::parse_capture_meta(bad, p), doctest::Contains("\"noise_free\""),
                         io_error);

    // a recorded bucket above the full well: the folder is refused, naming full_well_e
    const auto s = bright_target("sequential");
    render_options quiet;
    quiet.noise = false;
    quiet.supersampling = 1;
    auto sim = render(s.sc, s.dev, s.meta, sequential{}, quiet);
    const auto dir = std::filesystem::temp_directory_path() / "dtof_test_pipeline_well";
    std::filesystem::remove_all(dir);
    sim.cap.meta.full_well_e = 1000.0;
    io::write_capture(dir, sim.cap);
    CHECK_THROWS_WITH_AS(io::read_capture(dir), doctest::Contains("\"full_well_e\""), io_error);
    std::filesystem::remove_all(dir);

    // noise_free: exact, min_snr reported as not applied
    sim.cap.meta.full_well_e = s.dev.sensor.capacity_e();
    reconstruct_options o;
    o.threads = 1;
    const auto rec = dtof::reconstruct(sim.cap, o);
    CHECK(rec.noise.source == noise_source::exact);
    REQUIRE(!rec.not_applied.empty());
    CHECK(rec.not_applied[0].find("min_snr") != std::string::npos);
}

TEST_CASE("simultaneous captures: the closed forms in the SIMD kernels, against the truth") {
    // dual sensor with both pairs exposed at t = 0: quadrature (4 subframes) and the
    // exact ratio (3 subframes), each with and without the intensity planes
    for (plan_kind kind : {plan_kind::quadrature, plan_kind::three})
        for (keeps kept : {keeps::intensity, keeps::nothing}) {
            CAPTURE(int(kind));
            CAPTURE(int(kept));
            const auto expected =
                kind == plan_kind::quadrature ? estimator_kind::quadrature : estimator_kind::ratio;
            const auto r = run("dual_sensor", kept, 21, true, kind, expected);
            MESSAGE(
                to_string(expected)
                << std::string(kept == keeps::intensity ? " with intensity" : " without intensity")
                << ": valid " << 100 * r.valid_fraction << " %, std(z) velocity " << r.z_std
                << ", |z| > 4: " << 100 * r.beyond_4 << " %; wall RMSE / CRLB "
                << r.wall.rmse / r.wall.crlb << ", plate " << r.plate.rmse / r.plate.crlb
                << "; wall std(z) depth " << r.wall.depth_z2);
            CHECK(r.z_std >= 0.9);
            CHECK(r.z_std <= 1.1);
            CHECK(r.beyond_4 < 0.005);
            CHECK(r.wall.rmse / r.wall.crlb >= 0.9);
            CHECK(r.wall.rmse / r.wall.crlb <= 1.15);
            CHECK(r.wall.depth_z2 >= 0.9);
            CHECK(r.wall.depth_z2 <= 1.1);
            if (kind == plan_kind::quadrature) CHECK(r.valid_fraction >= 0.99);
        }
}

TEST_CASE("bad planes: mismatched intensity is an error, a non-finite A + B sample is no_data") {
    const auto s = bright_target("sequential");
    render_options noisy;
    noisy.supersampling = 1;
    auto sim = render(s.sc, s.dev, s.meta, sequential{}, noisy);
    reconstruct_options o;
    o.threads = 2;
    capture short_intensity = sim.cap;
    short_intensity.intensity.planes = 1;
    short_intensity.intensity.pixels.resize(std::size_t(W) * H);
    CHECK_THROWS_WITH_AS(dtof::reconstruct(short_intensity, o), doctest::Contains("intensity"),
                         domain_error);
    const std::size_t i = std::size_t(20) * W + 30;
    sim.cap.intensity.pixels[std::size_t(W) * H + i] = std::numeric_limits<float>::quiet_NaN();
    const auto rec = dtof::reconstruct(sim.cap, o);
    CHECK(rec.reason[i] == pixel_reason::no_data);
    CHECK(rec.counts[std::size_t(pixel_reason::no_data)] == 1);
    CHECK(std::isnan(rec.velocity_mps[i]));
    CHECK(std::isnan(rec.velocity_sigma_mps[i]));
}
