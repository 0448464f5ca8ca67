// Staggered subframes of a textured plate moving sideways and towards the
// camera, simulated without noise, reconstructed by the tool's pipeline
// without and with subframe alignment, against the simulator's truth at the
// reference time. The pixels that matter are those an edge (of the plate or
// of its texture) crosses during the capture: there the subframes see
// different surfaces unless they are aligned.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "dtof/align/align.hpp"
#include "dtof/layout/sequential.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "dtof/sim/sim.hpp"
#include "dtof/sim/write.hpp"

using namespace dtof;
using namespace dtof::sim;

namespace {

constexpr double lateral_mps = 4.0, approach_mps = 2.0, depth_m = 1.0, spacing_s = 6e-3;

struct setup {
    scene sc;
    device dev;
    capture_meta meta;
};

setup make_setup(plan_kind plan) {
    setup s;
    plate p;
    p.path = trajectory::uniform({-0.06, 0.0, depth_m}, {lateral_mps, 0.0, -approach_mps});
    p.axes = tilted_frame(-0.35, 0.0); // turned so that the sideways motion adds to the approach
    p.half_width_m = 0.12;
    p.half_height_m = 0.09;
    p.albedo = albedo_pattern::checker(0.6, 0.3, 0.03);
    s.sc.add("plate", p).add("wall", wall_at(2.0, albedo_pattern::checker(0.5, 0.2, 0.1)));
    const auto preset = pmd19k(); // 160 x 120, F = 140 px
    s.dev = {preset.camera, preset.sensor, preset.light};
    meta_request r;
    r.plan = make_plan(preset.frequency_hz, preset.exposure_s);
    r.subframes = plan;
    r.layout = "sequential";
    r.width = preset.camera.width;
    r.height = preset.camera.height;
    r.timing.spacing_s = spacing_s; // 4 T: the generator stays phase-synchronous
    r.camera = preset.camera.intrinsics;
    s.meta = make_meta(r);
    return s;
}

struct band_stats {
    std::size_t pixels = 0, valid = 0, good = 0;
    double rmse = 0.0;
    double bad_fraction_of_valid() const {
        return valid ? 1.0 - static_cast<double>(good) / static_cast<double>(valid) : 1.0;
    }
    double good_fraction() const {
        return pixels ? static_cast<double>(good) / static_cast<double>(pixels) : 0.0;
    }
};

constexpr double tolerance_mps = 0.5;

band_stats stats_on(const reconstruction& r, const ground_truth& truth,
                    const std::vector<bool>& mask) {
    band_stats b;
    double sq = 0.0;
    for (std::size_t i = 0; i < mask.size(); ++i) {
        if (!mask[i]) continue;
        ++b.pixels;
        if (r.reason[i] != pixel_reason::ok) continue;
        ++b.valid;
        const double e = static_cast<double>(r.velocity_mps[i]) - truth.velocity_mps[i];
        sq += e * e;
        b.good += std::fabs(e) <= tolerance_mps;
    }
    b.rmse = b.valid ? std::sqrt(sq / static_cast<double>(b.valid)) : 0.0;
    return b;
}

void print(const char* what, const band_stats& b) {
    std::printf("  %-34s %5zu px, valid %5.1f %%, RMSE %7.3f m/s, |e| > %.1f m/s: %5.1f %% of "
                "valid, within: %5.1f %% of all\n",
                what, b.pixels,
                100.0 * static_cast<double>(b.valid) / static_cast<double>(b.pixels), b.rmse,
                tolerance_mps, 100.0 * b.bad_fraction_of_valid(), 100.0 * b.good_fraction());
}

} // namespace

TEST_CASE("alignment removes the velocity artifacts of lateral motion at edges") {
    for (const plan_kind plan : {plan_kind::three, plan_kind::quadrature}) {
        CAPTURE(plan_name(plan));
        const setup s = make_setup(plan);
        render_options ro;
        ro.noise = false;
        ro.supersampling = 2;
        const simulation sim = render(s.sc, s.dev, s.meta, dtof::sequential{}, ro);
        // the truth at the reference time, also where an edge crosses later
        const ground_truth truth = render_truth(s.sc, s.dev, s.meta, s.meta.reference_time_s, 2);
        const int W = s.meta.width, H = s.meta.height;

        // pixels whose centre ray meets another surface or albedo at some subframe's start
        std::vector<bool> swept(static_cast<std::size_t>(W * H)), surface(swept.size()),
            one_surface(swept.size());
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t i = static_cast<std::size_t>(y * W + x);
                surface[i] = std::isfinite(truth.velocity_mps[i]);
                if (!surface[i]) continue;
                const vec3 n = s.dev.camera.ray(x, y);
                const auto at_ref = s.sc.trace(n, s.meta.reference_time_s);
                one_surface[i] = true;
                for (const auto& sf : s.meta.subframes) {
                    const auto h = s.sc.trace(n, sf.start_s);
                    if (!h || h->surface_id() != at_ref->surface_id()) one_surface[i] = false;
                    if (!one_surface[i] || h->hit.albedo != at_ref->hit.albedo) swept[i] = true;
                }
            }

        reconstruct_options o;
        o.threads = 2;
        // the closed forms, exact but for the motion between the subframes
        o.estimator = plan == plan_kind::three ? estimator_kind::ratio : estimator_kind::quadrature;
        const auto plain = dtof::reconstruct(sim.cap, o);
        o.align = true;
        const auto aligned = dtof::reconstruct(sim.cap, o);
        REQUIRE(aligned.alignment.applied);
        CHECK(aligned.alignment.reference == 0);

        // the flow against the true image motion: a point of the plate seen at
        // pixel p at the reference time moves with the plate and projects to
        // F (P + v t) / z + c at time t; the wall stays where it is
        const pinhole cam = s.dev.camera.intrinsics;
        const vec3 v{lateral_mps, 0.0, -approach_mps};
        for (std::size_t j = 1; j < s.meta.subframes.size(); ++j) {
            const double t = s.meta.subframes[j].start_s - s.meta.reference_time_s;
            const auto a = align_subframe(
                image_view<const float>(sim.cap.intensity.plane(0), W, H),
                image_view<const float>(sim.cap.intensity.plane(static_cast<int>(j)), W, H));
            std::vector<double> plate_epe, wall_epe;
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y * W + x);
                    if (!surface[i] || !one_surface[i] || !a.keep(x, y)) continue;
                    const vec3 n = s.dev.camera.ray(x, y);
                    const auto hit = s.sc.trace(n, s.meta.reference_time_s);
                    double tx = x, ty = y;
                    if (hit->object == 0) {
                        const vec3 P = n * hit->hit.range_m + v * t;
                        tx = cam.focal_px * P.x / P.z + cam.cx;
                        ty = cam.focal_px * P.y / P.z + cam.cy;
                    }
                    const double e =
                        std::hypot(a.flow.dx(x, y) - (tx - x), a.flow.dy(x, y) - (ty - y));
                    (hit->object == 0 ? plate_epe : wall_epe).push_back(e);
                }
            REQUIRE(plate_epe.size() > 300);
            auto mean_of = [](const std::vector<double>& e) {
                double m = 0.0;
                for (double x : e)
                    m += x;
                return m / static_cast<double>(e.size());
            };
            std::sort(plate_epe.begin(), plate_epe.end());
            const double p95 = plate_epe[plate_epe.size() * 95 / 100];
            std::printf("  subframe %zu (%.0f ms): plate moves %.1f px, flow EPE on the plate mean "
                        "%.3f p95 %.3f px (%zu px), on the wall mean %.4f px; %zu px dropped\n",
                        j, t * 1e3, 140.0 * lateral_mps * t / depth_m, mean_of(plate_epe), p95,
                        plate_epe.size(), mean_of(wall_epe), a.dropped);
            // the checker cells are 4 px and rendered with 2 x 2 rays: their edges are
            // staircases, which limits the match to a few tenths of a pixel
            CHECK(mean_of(plate_epe) < 0.35);
            CHECK(p95 < 0.6);
            CHECK(mean_of(wall_epe) < 0.25);
        }

        const auto before = stats_on(plain, truth, swept), after = stats_on(aligned, truth, swept);
        const auto all_before = stats_on(plain, truth, surface),
                   all_after = stats_on(aligned, truth, surface);
        std::printf("%s plan, sequential, %.0f ms apart, plate %.0f m/s sideways, %.0f m/s "
                    "approaching:\n",
                    std::string(plan_name(plan)).c_str(), spacing_s * 1e3, lateral_mps,
                    approach_mps);
        print("swept by an edge, not aligned", before);
        print("swept by an edge, aligned", after);
        print("every surface pixel, not aligned", all_before);
        print("every surface pixel, aligned", all_after);

        CHECK(before.pixels > 800);
        // not aligned: most swept pixels are wrong
        CHECK(before.good_fraction() < 0.4);
        CHECK(before.rmse > 2.0);
        // aligned: most are right, and what is wrong is mostly marked invalid
        CHECK(after.good_fraction() > 0.7);
        CHECK(after.rmse < 0.25 * before.rmse);
        CHECK(after.bad_fraction_of_valid() < 0.12);
        CHECK(all_after.rmse < 0.25 * all_before.rmse);
        // the pixels a subframe has no source for are at the leading and trailing edges
        CHECK(all_after.valid > all_after.pixels * 9 / 10);
    }
}

TEST_CASE("alignment needs the intensity planes, and leaves simultaneous subframes alone") {
    setup s = make_setup(plan_kind::three);
    render_options ro;
    ro.noise = false;
    ro.supersampling = 1;
    ro.intensity = false;
    const simulation dark = render(s.sc, s.dev, s.meta, dtof::sequential{}, ro);
    reconstruct_options o;
    o.threads = 1;
    o.estimator = estimator_kind::ratio;
    o.align = true;
    CHECK_THROWS_AS(dtof::reconstruct(dark.cap, o), align_error);

    // every subframe exposed at once: nothing to warp, the same maps
    for (auto& sf : s.meta.subframes)
        sf.start_s = 0.0;
    ro.intensity = true;
    const simulation together = render(s.sc, s.dev, s.meta, dtof::sequential{}, ro);
    o.align = false;
    const auto plain = dtof::reconstruct(together.cap, o);
    o.align = true;
    const auto aligned = dtof::reconstruct(together.cap, o);
    CHECK(aligned.alignment.applied);
    for (const auto& e : aligned.alignment.subframes)
        CHECK_FALSE(e.warped);
    CHECK(aligned.counts == plain.counts);
    bool same = true;
    for (std::size_t i = 0; i < plain.velocity_mps.size(); ++i)
        if (plain.reason[i] == pixel_reason::ok)
            same = same && plain.velocity_mps[i] == aligned.velocity_mps[i];
    CHECK(same);
}

TEST_CASE("the aligned reconstruction is the same for 1, 2 and 5 threads") {
    const setup s = make_setup(plan_kind::three);
    render_options ro;
    ro.noise = true;
    ro.seed = 9;
    const simulation sim = render(s.sc, s.dev, s.meta, dtof::sequential{}, ro);
    reconstruct_options o;
    o.estimator = estimator_kind::ratio;
    o.align = true;
    o.denoise = true;
    o.threads = 1;
    const auto one = dtof::reconstruct(sim.cap, o);
    for (int threads : {2, 5}) {
        CAPTURE(threads);
        o.threads = threads;
        const auto many = dtof::reconstruct(sim.cap, o);
        CHECK(many.counts == one.counts);
        CHECK(many.reason.pixels == one.reason.pixels);
        bool same = true;
        for (std::size_t i = 0; i < one.velocity_mps.size(); ++i)
            if (one.reason[i] == pixel_reason::ok)
                same =
                    same &&
                    std::memcmp(&one.velocity_mps[i], &many.velocity_mps[i], sizeof(float)) == 0 &&
                    std::memcmp(&one.raw_velocity_mps[i], &many.raw_velocity_mps[i],
                                sizeof(float)) == 0;
        CHECK(same);
        for (std::size_t j = 0; j < one.alignment.subframes.size(); ++j)
            CHECK(many.alignment.subframes[j].dropped == one.alignment.subframes[j].dropped);
    }
}
