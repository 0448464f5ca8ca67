// The pooled denoiser measured against the simulator's truth: simultaneous
// dual-sensor quadrature captures of the target plate and the fan (pmd19k, and
// at 4x its light), reconstructed raw, with the binning non-local means and
// with pooling, against an oracle that pools for each pixel exactly the pixels
// of its 9 x 9 window that see the same surface with the same true velocity
// (from the scene traced per pixel), whose error is the Cramer-Rao bound of
// one pixel over the root of the pool's size. Reported: the RMSEs, the width
// of moving velocity edges, the depth RMSEs, and the spread of the errors
// over their sigmas.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <dtof/denoise/pooled.hpp>
#include <dtof/layout/registry.hpp>
#include <dtof/pipeline/pipeline.hpp>
#include <dtof/sim/sim.hpp>

using namespace dtof;

namespace {

struct rendered {
    capture_meta meta;
    sim::simulation sim;
    std::vector<int> surface; ///< surface id at the reference time, -1 for none
};

// As `dtof simulate --preset pmd19k --plan quadrature --layout dual_sensor --simultaneous`
// builds it (default supersampling 2), with the device's illumination scaled by `light`
// and its full well by `well`.
rendered render_case(const std::string& scene_name, double light, double well, std::uint64_t seed,
                     bool noise = true) {
    sim::camera_preset p = sim::pmd19k();
    p.light.photons_per_s_at_1m *= light;
    if (well != 1.0) sim::set_full_well(p.sensor, well * p.sensor.full_well_e);
    const sim::device dev{p.camera, p.sensor, p.light};
    sim::meta_request r;
    r.plan = make_plan(p.frequency_hz, p.exposure_s);
    r.subframes = sim::plan_kind::quadrature;
    r.layout = "dual_sensor";
    r.width = p.camera.width;
    r.height = p.camera.height;
    r.camera = p.camera.intrinsics;
    r.timing.spacing_s = p.subframe_spacing_s;
    r.timing.simultaneous = true;
    rendered out;
    out.meta = sim::make_meta(r);
    sim::render_options o;
    o.supersampling = 2;
    o.seed = seed;
    o.noise = noise;
    const sim::scene sc = sim::make_scene(scene_name);
    out.sim = sim::render(sc, dev, out.meta, layout_of(out.meta), o);
    out.surface.assign(static_cast<std::size_t>(r.width * r.height), -1);
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x) {
            const auto hit = sc.trace(dev.camera.ray(x, y), out.meta.reference_time_s);
            if (hit) out.surface[static_cast<std::size_t>(y * r.width + x)] = hit->surface_id();
        }
    return out;
}

/// The measurements reconstruct() pools, demultiplexed here with their noise (the
/// noise model at A + B, without the layout's noise scale); pooled where the
/// measurements are sound, estimated where the raw estimate is valid.
struct measurements {
    std::vector<detail::subframe_image> values;
    std::array<image_buffer<float>, 4> var; ///< h0, h90, m0, m90
    image_buffer<std::uint8_t> usable, estimate;
    pooled_measurements view() const {
        return {values[0].value.view(), values[1].value.view(), values[2].value.view(),
                values[3].value.view(), var[0].view(),          var[1].view(),
                var[2].view(),          var[3].view(),          usable.view(),
                estimate.view()};
    }
};

measurements measurements_of(const capture& cap, const reconstruction& raw) {
    const capture_meta& meta = cap.meta;
    const any_layout layout = layout_of(meta);
    const plan_roles roles = find_roles(meta);
    measurements m;
    const int role[4] = {roles.h0, roles.h90, roles.m0, roles.m90};
    for (int k = 0; k < 4; ++k) {
        m.values.push_back(detail::demultiplexed(layout, meta, cap.raw, role[k], true));
        const auto sums = detail::demultiplexed(layout, meta, cap.intensity, role[k], false);
        m.var[static_cast<std::size_t>(k)] = image_buffer<float>(meta.width, meta.height);
        for (std::size_t i = 0; i < sums.value.size(); ++i)
            m.var[static_cast<std::size_t>(k)].pixels[i] =
                static_cast<float>(raw.noise.variance(sums.value[i]));
    }
    m.usable = image_buffer<std::uint8_t>(meta.width, meta.height, 0);
    m.estimate = m.usable;
    for (std::size_t i = 0; i < m.usable.pixels.size(); ++i) {
        const pixel_reason r = raw.reason.pixels[i];
        m.estimate.pixels[i] = r == pixel_reason::ok ? 1 : 0;
        m.usable.pixels[i] = r == pixel_reason::ok || r == pixel_reason::out_of_range ||
                                     r == pixel_reason::low_signal
                                 ? 1
                                 : 0;
    }
    return m;
}

/// 10-90 % width [pixels] of the mean normalised profile across the velocity
/// steps of at least `min_step` between two true surfaces, along rows and
/// columns. A step is between pixels a and a + g (g = 1, or 2 with a mixed
/// pixel between) with 4 pixels of its own surface on either side; profiles
/// of one gap are averaged and the gaps' widths weighted by their counts.
double edge_width(const image_buffer<float>& v, const image_buffer<float>& truth,
                  const std::vector<int>& surface, double min_step) {
    const int w = v.width, h = v.height;
    constexpr int side = 5;
    double width_sum = 0;
    int crossings = 0;
    for (int g = 1; g <= 2; ++g) {
        const int n = 2 * side + g - 1; // samples a - side + 1 .. a + g + side - 1
        std::vector<double> profile(static_cast<std::size_t>(n), 0.0);
        int count = 0;
        for (int dir = 0; dir < 2; ++dir) {
            const int len = dir == 0 ? w : h, lines = dir == 0 ? h : w;
            for (int line = 0; line < lines; ++line) {
                auto idx = [&](int t) {
                    return dir == 0 ? static_cast<std::size_t>(line * w + t)
                                    : static_cast<std::size_t>(t * w + line);
                };
                for (int a = side - 1; a + g + side - 1 < len; ++a) {
                    const int sa = surface[idx(a)], sb = surface[idx(a + g)];
                    if (sa < 0 || sb < 0 || sa == sb) continue;
                    const float va = truth.pixels[idx(a)], vb = truth.pixels[idx(a + g)];
                    if (!std::isfinite(va) || !std::isfinite(vb) || std::fabs(vb - va) < min_step)
                        continue;
                    if (g == 2 && std::isfinite(truth.pixels[idx(a + 1)])) continue;
                    bool clean = true;
                    for (int t = 0; t < side && clean; ++t)
                        clean = surface[idx(a - t)] == sa && surface[idx(a + g + t)] == sb &&
                                std::isfinite(truth.pixels[idx(a - t)]) &&
                                std::isfinite(truth.pixels[idx(a + g + t)]);
                    for (int t = a - side + 1; t <= a + g + side - 1 && clean; ++t)
                        clean = std::isfinite(v.pixels[idx(t)]);
                    if (!clean) continue;
                    for (int t = 0; t < n; ++t)
                        profile[static_cast<std::size_t>(t)] +=
                            (v.pixels[idx(a - side + 1 + t)] - va) / (vb - va);
                    ++count;
                }
            }
        }
        if (count == 0) continue;
        for (double& p : profile)
            p /= count;
        // the first crossing of a level from the left, linearly interpolated
        auto crossing = [&](double level) {
            for (int t = 0; t + 1 < n; ++t) {
                const double p0 = profile[static_cast<std::size_t>(t)],
                             p1 = profile[static_cast<std::size_t>(t + 1)];
                if (p0 < level && p1 >= level) return t + (level - p0) / (p1 - p0);
            }
            return std::numeric_limits<double>::quiet_NaN();
        };
        // the last crossing of 0.1 before the first of 0.9 would be stricter; the mean
        // profile is monotonic enough here that the first of each is the edge
        width_sum += count * (crossing(0.9) - crossing(0.1));
        crossings += count;
    }
    return crossings ? width_sum / crossings : std::numeric_limits<double>::quiet_NaN();
}

double robust_spread(std::vector<double> z) {
    if (z.empty()) return std::numeric_limits<double>::quiet_NaN();
    auto median = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    const double m = median(z);
    for (double& x : z)
        x = std::fabs(x - m);
    return 1.4826 * median(z);
}

struct row {
    double raw = 0, nlm = 0, pooled = 0, oracle = 0, oracle_sigma = 0, raw_sigma = 0;
    double interior_pooled = 0, interior_oracle = 0;
    double edge_raw = 0, edge_pooled = 0, edge_oracle = 0;
    double depth_raw = 0, depth_pooled = 0, depth_oracle = 0; ///< interior
    double depth_raw_all = 0, depth_pooled_all = 0, depth_oracle_all = 0;
    double z_v = 0, z_v_robust = 0, z_d = 0, z_d_robust = 0, z_oracle = 0, z_raw = 0;
    double bias_pooled = 0, bias_oracle = 0, bias_nlm = 0; ///< mean error where moving
    std::size_t moving = 0;                                ///< evaluated pixels on moving surfaces
    double pool_size = 0, oracle_size = 0;
    std::size_t pixels = 0, interior = 0;
};

double rms_of(const std::vector<double>& z) {
    double s = 0;
    for (double x : z)
        s += x * x;
    return z.empty() ? std::numeric_limits<double>::quiet_NaN()
                     : std::sqrt(s / static_cast<double>(z.size()));
}

// `tolerance_mps`: the oracle's "same true velocity".
row measure(const std::string& scene_name, double light, double tolerance_mps, double well = 1.0) {
    const rendered c = render_case(scene_name, light, well, 7);
    const capture& cap = c.sim.cap;
    reconstruct_options o;
    o.threads = 2;
    const reconstruction raw = reconstruct(cap, o);
    REQUIRE(raw.used == estimator_kind::quadrature);
    o.denoise = true;
    o.denoiser = denoise_method::binning_nlm;
    const reconstruction nlm = reconstruct(cap, o);
    CHECK_FALSE(nlm.sigma_describes_denoised);
    o.denoiser = denoise_method::automatic; // pooled for the closed forms
    const reconstruction pooled = reconstruct(cap, o);
    REQUIRE(pooled.sigma_describes_denoised);

    // the pipeline's pooling is pooled_denoise on the measurements demultiplexed here
    const measurements m = measurements_of(cap, raw);
    const double mid = c.meta.subframes[static_cast<std::size_t>(find_roles(c.meta).m0)].start_s +
                       0.5 * c.meta.exposure_s - c.meta.reference_time_s;
    const pooled_maps pool =
        pooled_denoise(raw.plan, pooled_estimator::quadrature, m.view(), mid, {}, 1);
    CHECK(std::memcmp(pool.velocity.pixels.data(), pooled.velocity_mps.pixels.data(),
                      pool.velocity.pixels.size() * sizeof(float)) == 0);
    CHECK(std::memcmp(pool.depth.pixels.data(), pooled.depth_m.pixels.data(),
                      pool.depth.pixels.size() * sizeof(float)) == 0);

    const auto& tv = c.sim.truth.velocity_mps;
    const auto& td = c.sim.truth.depth_m;
    const int w = c.meta.width, h = c.meta.height;
    auto oracle_similarity = [&](int px, int py, int qx, int qy) {
        const std::size_t p = static_cast<std::size_t>(py * w + px),
                          q = static_cast<std::size_t>(qy * w + qx);
        const bool same = c.surface[p] >= 0 && c.surface[p] == c.surface[q] &&
                          std::isfinite(tv.pixels[p]) && std::isfinite(tv.pixels[q]) &&
                          std::fabs(tv.pixels[p] - tv.pixels[q]) <= tolerance_mps;
        return same ? 1.0 : 0.0;
    };
    const pooled_maps oracle = pool_measurements(raw.plan, pooled_estimator::quadrature, m.view(),
                                                 mid, 4, oracle_similarity, 2);

    // depth's oracle: the same surface, whatever the velocity (on the fan the contours of
    // speed cross those of depth)
    auto surface_similarity = [&](int px, int py, int qx, int qy) {
        const std::size_t p = static_cast<std::size_t>(py * w + px),
                          q = static_cast<std::size_t>(qy * w + qx);
        return c.surface[p] >= 0 && c.surface[p] == c.surface[q] && std::isfinite(tv.pixels[p]) &&
                       std::isfinite(tv.pixels[q])
                   ? 1.0
                   : 0.0;
    };
    const pooled_maps depth_oracle = pool_measurements(raw.plan, pooled_estimator::quadrature,
                                                       m.view(), mid, 4, surface_similarity, 2);

    // The edges without noise: the pools' weights and membership from the noisy capture,
    // applied to the noise-free measurements of the same scene (the mean response).
    const rendered exact = render_case(scene_name, light, well, 7, false);
    measurements clean = measurements_of(exact.sim.cap, raw);
    clean.var = m.var;
    clean.usable = m.usable;
    clean.estimate = m.estimate;
    const phasor_similarity noisy_similarity(m.view(), pooled_options{});
    const pooled_maps edge_pooled = pool_measurements(raw.plan, pooled_estimator::quadrature,
                                                      clean.view(), mid, 4, noisy_similarity, 2);
    const pooled_maps edge_oracle = pool_measurements(raw.plan, pooled_estimator::quadrature,
                                                      clean.view(), mid, 4, oracle_similarity, 2);
    const pooled_maps edge_raw = pool_measurements(raw.plan, pooled_estimator::quadrature,
                                                   clean.view(), mid, 0, oracle_similarity, 2);

    // interior: the 3 x 3 neighbourhood sees one surface (the second sensor's
    // registration mixes the edges of every measurement, raw or pooled)
    auto interior = [&](std::size_t i) {
        const int x = static_cast<int>(i) % w, y = static_cast<int>(i) / w;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const int X = std::clamp(x + dx, 0, w - 1), Y = std::clamp(y + dy, 0, h - 1);
                const std::size_t k = static_cast<std::size_t>(Y * w + X);
                if (c.surface[k] != c.surface[i] || !std::isfinite(tv.pixels[k])) return false;
            }
        return true;
    };
    row out;
    std::vector<double> e_raw, e_nlm, e_pool, e_or, s_or, s_raw, ei_pool, ei_or, d_raw, d_pool,
        d_or, da_raw, da_pool, da_or, zv, zd, zo, zr, b_pool, b_or, b_nlm;
    double sz = 0, so = 0;
    for (std::size_t i = 0; i < tv.pixels.size(); ++i) {
        if (raw.reason.pixels[i] != pixel_reason::ok || !std::isfinite(tv.pixels[i]) ||
            !std::isfinite(td.pixels[i]) || !std::isfinite(oracle.velocity.pixels[i]) ||
            !std::isfinite(depth_oracle.depth.pixels[i]) ||
            !std::isfinite(pooled.velocity_mps.pixels[i]))
            continue;
        const double t = tv.pixels[i], d = td.pixels[i];
        e_raw.push_back(raw.velocity_mps.pixels[i] - t);
        e_nlm.push_back(nlm.velocity_mps.pixels[i] - t);
        e_pool.push_back(pooled.velocity_mps.pixels[i] - t);
        e_or.push_back(oracle.velocity.pixels[i] - t);
        s_or.push_back(oracle.velocity_sigma.pixels[i]);
        s_raw.push_back(raw.velocity_sigma_mps.pixels[i]);
        da_raw.push_back(raw.depth_m.pixels[i] - d);
        da_pool.push_back(pooled.depth_m.pixels[i] - d);
        da_or.push_back(depth_oracle.depth.pixels[i] - d);
        sz += pool.pixels.pixels[i];
        so += oracle.pixels.pixels[i];
        if (std::fabs(t) > 0.5) {
            b_pool.push_back(e_pool.back());
            b_or.push_back(e_or.back());
            b_nlm.push_back(e_nlm.back());
        }
        ++out.pixels;
        if (!interior(i)) continue;
        ++out.interior;
        ei_pool.push_back(e_pool.back());
        ei_or.push_back(e_or.back());
        d_raw.push_back(da_raw.back());
        d_pool.push_back(da_pool.back());
        d_or.push_back(da_or.back());
        zv.push_back(e_pool.back() / pooled.velocity_sigma_mps.pixels[i]);
        zd.push_back(da_pool.back() / pooled.depth_sigma_m.pixels[i]);
        zo.push_back(e_or.back() / oracle.velocity_sigma.pixels[i]);
        zr.push_back(e_raw.back() / raw.velocity_sigma_mps.pixels[i]);
    }
    REQUIRE(out.interior > 1000);
    auto mean = [](const std::vector<double>& v) {
        double s = 0;
        for (double x : v)
            s += x;
        return v.empty() ? 0.0 : s / static_cast<double>(v.size());
    };
    out.raw = rms_of(e_raw);
    out.nlm = rms_of(e_nlm);
    out.pooled = rms_of(e_pool);
    out.oracle = rms_of(e_or);
    out.oracle_sigma = rms_of(s_or);
    out.raw_sigma = rms_of(s_raw);
    out.interior_pooled = rms_of(ei_pool);
    out.interior_oracle = rms_of(ei_or);
    out.depth_raw = rms_of(d_raw);
    out.depth_pooled = rms_of(d_pool);
    out.depth_oracle = rms_of(d_or);
    out.depth_raw_all = rms_of(da_raw);
    out.depth_pooled_all = rms_of(da_pool);
    out.depth_oracle_all = rms_of(da_or);
    out.pool_size = sz / static_cast<double>(out.pixels);
    out.oracle_size = so / static_cast<double>(out.pixels);
    out.z_v = rms_of(zv);
    out.z_v_robust = robust_spread(zv);
    out.z_d = rms_of(zd);
    out.z_d_robust = robust_spread(zd);
    out.z_oracle = rms_of(zo);
    out.z_raw = rms_of(zr);
    out.bias_pooled = mean(b_pool);
    out.bias_oracle = mean(b_or);
    out.bias_nlm = mean(b_nlm);
    out.moving = b_pool.size();
    std::size_t moving_surface = 0, saturated = 0;
    for (std::size_t i = 0; i < tv.pixels.size(); ++i)
        if (std::fabs(tv.pixels[i]) > 0.5) {
            ++moving_surface;
            saturated += raw.reason.pixels[i] == pixel_reason::saturated;
        }
    const double step = 1.0;
    out.edge_raw = edge_width(edge_raw.velocity, tv, c.surface, step);
    out.edge_pooled = edge_width(edge_pooled.velocity, tv, c.surface, step);
    out.edge_oracle = edge_width(edge_oracle.velocity, tv, c.surface, step);
    MESSAGE(
        scene_name << " x" << light << " light, x" << well << " well: velocity RMSE raw " << out.raw
                   << " (sigma " << out.raw_sigma << ", z " << out.z_raw << "), nlm " << out.nlm
                   << ", pooled " << out.pooled << ", oracle " << out.oracle << " (sigma "
                   << out.oracle_sigma << ", z " << out.z_oracle << "), pooled / oracle "
                   << out.pooled / out.oracle << "; interior pooled " << out.interior_pooled
                   << " oracle " << out.interior_oracle << "; bias on moving pooled "
                   << out.bias_pooled << " oracle " << out.bias_oracle << " nlm " << out.bias_nlm
                   << " over " << out.moving << " px (" << saturated << " of " << moving_surface
                   << " moving saturated); edge width raw " << out.edge_raw << ", pooled "
                   << out.edge_pooled << ", oracle " << out.edge_oracle
                   << " px; depth RMSE interior raw " << out.depth_raw * 1e3 << ", pooled "
                   << out.depth_pooled * 1e3 << ", oracle " << out.depth_oracle * 1e3
                   << " mm (all: " << out.depth_raw_all * 1e3 << ", " << out.depth_pooled_all * 1e3
                   << ", " << out.depth_oracle_all * 1e3 << "); z rms/robust velocity " << out.z_v
                   << "/" << out.z_v_robust << ", depth " << out.z_d << "/" << out.z_d_robust
                   << "; pool size " << out.pool_size << ", oracle " << out.oracle_size << "; "
                   << out.pixels << " pixels, " << out.interior << " interior");
    return out;
}

} // namespace

// The oracle's "same true velocity": within 0.1 m/s, below 2 % of the smallest pooled
// sigma here (~7 m/s at 4x light), so the spread of true velocities it pools adds
// nothing measurable to its error, while the fan's speed, growing 0.17 m/s per pixel
// along the radius, still leaves it bands of about 5 pixels across.
constexpr double same_velocity_mps = 0.1;

void check_row(const row& r) {
    // the targets: within 1.5x the oracle with a 9 x 9 window (measured 0.99 to 1.01),
    // moving edges within 2 pixels 10-90 % (measured 1.5 to 1.6)
    CHECK(r.pooled / r.oracle <= 1.1);
    if (r.moving > 0) CHECK(r.edge_pooled <= 2.0);
    // the sigma after pooling describes the pooled value
    CHECK(r.z_v >= 0.85);
    CHECK(r.z_v <= 1.15);
    CHECK(r.z_v_robust >= 0.85);
    CHECK(r.z_v_robust <= 1.15);
    // depth: the pools average phasors over the depth gradient of tilted surfaces, a
    // bias the sigma leaves out (measured 0.96 to 1.13)
    CHECK(r.z_d >= 0.85);
    CHECK(r.z_d <= 1.2);
    CHECK(r.z_oracle >= 0.85);
    CHECK(r.z_oracle <= 1.15);
    // far better than the raw map and the velocity-map non-local means
    CHECK(r.pooled < r.raw / 3);
    CHECK(r.pooled < r.nlm);
    CHECK(r.depth_pooled < r.depth_raw / 3);
}

TEST_CASE("pooled denoising of the target plate, pmd19k") {
    check_row(measure("target", 1.0, same_velocity_mps));
}

TEST_CASE("pooled denoising of the target plate, 4x the light") {
    check_row(measure("target", 4.0, same_velocity_mps));
}

TEST_CASE("pooled denoising of the fan, pmd19k") {
    check_row(measure("fan", 1.0, same_velocity_mps));
}

TEST_CASE("pooled denoising of the fan, 4x the light") {
    // the blades at 0.6 m fill the full well: only the wall is measured
    const row r = measure("fan", 4.0, same_velocity_mps);
    CHECK(r.moving == 0);
    check_row(r);
    // with a full well 4x deeper the blades are measured at 4x the light
    const row deep = measure("fan", 4.0, same_velocity_mps, 4.0);
    CHECK(deep.moving > 2000);
    check_row(deep);
}

TEST_CASE("reconstruct's pooled denoising: the same bits on 1, 2 and 5 threads") {
    const rendered c = render_case("fan", 1.0, 1.0, 3);
    reconstruct_options o;
    o.denoise = true;
    o.denoiser = denoise_method::pooled;
    o.threads = 1;
    const reconstruction one = reconstruct(c.sim.cap, o);
    REQUIRE(one.sigma_describes_denoised);
    auto same = [](const image_buffer<float>& a, const image_buffer<float>& b) {
        return a.pixels.size() == b.pixels.size() &&
               std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
    };
    for (int t : {2, 5}) {
        CAPTURE(t);
        o.threads = t;
        const reconstruction r = reconstruct(c.sim.cap, o);
        CHECK(same(one.velocity_mps, r.velocity_mps));
        CHECK(same(one.depth_m, r.depth_m));
        CHECK(same(one.velocity_sigma_mps, r.velocity_sigma_mps));
        CHECK(same(one.depth_sigma_m, r.depth_sigma_m));
        CHECK(same(one.raw_velocity_mps, r.raw_velocity_mps));
    }
    // invalid pixels stay NaN, valid ones stay valid
    for (std::size_t i = 0; i < one.reason.pixels.size(); ++i) {
        const bool ok = one.reason.pixels[i] == pixel_reason::ok;
        if (ok != std::isfinite(one.velocity_mps.pixels[i])) {
            CHECK(ok == std::isfinite(one.velocity_mps.pixels[i]));
            break;
        }
    }
}

TEST_CASE("pooled denoising where it cannot run: the non-local means, said so") {
    // a noise-free capture has no noise to weight the pools by
    const rendered c = render_case("target", 1.0, 1.0, 3, false);
    reconstruct_options o;
    o.denoise = true;
    o.denoiser = denoise_method::pooled;
    const reconstruction r = reconstruct(c.sim.cap, o);
    CHECK(r.denoising.applied);
    CHECK_FALSE(r.sigma_describes_denoised);
    bool said = false;
    for (const auto& s : r.not_applied)
        said = said || s.find("pooled denoiser") != std::string::npos;
    CHECK(said);
    // automatic picks the non-local means there without a note
    o.denoiser = denoise_method::automatic;
    const reconstruction a = reconstruct(c.sim.cap, o);
    CHECK(a.not_applied.size() + 1 == r.not_applied.size());
}
