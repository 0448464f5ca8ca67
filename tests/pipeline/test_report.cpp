// What a reconstruction reports about itself: the errors over the steady and
// the unsteady pixels apart (computed here by hand on tiny maps), the
// noise-limited check against speeds and sigmas drawn here, and the text
// report naming the pixels of every number.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "dtof/pipeline/pipeline.hpp"

using namespace dtof;

namespace {

constexpr float no_value = std::numeric_limits<float>::quiet_NaN();

reconstruction blank(int w, int h) {
    reconstruction r;
    r.velocity_mps = image_buffer<float>(w, h, 0.0f);
    r.depth_m = image_buffer<float>(w, h, 1.0f);
    r.amplitude = image_buffer<float>(w, h, 1.0f);
    r.velocity_sigma_mps = image_buffer<float>(w, h, 1.0f);
    r.depth_sigma_m = image_buffer<float>(w, h, 0.01f);
    r.reason = image_buffer<pixel_reason>(w, h, pixel_reason::ok);
    r.counts[0] = static_cast<std::size_t>(w) * h;
    return r;
}

} // namespace

TEST_CASE("compare: steady and unsteady pixels are counted and measured apart") {
    // 4 x 2: pixels 0..3 steady, 4..5 unsteady, 6 unsteady but invalid, 7 no surface.
    reconstruction r = blank(4, 2);
    const float est[8] = {1, -1, 2, 0, 10, -6, 0, 5};
    for (int i = 0; i < 8; ++i)
        r.velocity_mps.pixels[static_cast<std::size_t>(i)] = est[i];
    r.reason.pixels[6] = pixel_reason::ambiguous;
    r.velocity_mps.pixels[6] = no_value;
    r.counts = {};
    r.counts[0] = 7;
    r.counts[static_cast<std::size_t>(pixel_reason::ambiguous)] = 1;
    scene_truth t;
    t.velocity_mps = image_buffer<float>(4, 2, 0.0f);
    t.depth_m = image_buffer<float>(4, 2, 1.0f);
    t.velocity_mps.pixels[7] = t.depth_m.pixels[7] = no_value;
    t.unsteady = image_buffer<std::uint8_t>(4, 2, std::uint8_t{0});
    t.unsteady.pixels[4] = t.unsteady.pixels[5] = t.unsteady.pixels[6] = 1;

    const truth_comparison c = compare(r, t);
    CHECK(c.truth_pixels == 4);
    CHECK(c.valid_pixels == 4);
    CHECK(c.velocity.count == 4);
    CHECK(c.velocity.rmse == doctest::Approx(std::sqrt((1.0 + 1 + 4 + 0) / 4)));
    CHECK(c.velocity.max_abs == doctest::Approx(2.0));
    CHECK(c.velocity.median_sigma == doctest::Approx(1.0));
    CHECK(c.unsteady.truth_pixels == 3);
    CHECK(c.unsteady.valid_pixels == 2);
    CHECK(c.unsteady.velocity.rmse == doctest::Approx(std::sqrt((100.0 + 36) / 2)));
    CHECK(c.unsteady.valid_fraction() == doctest::Approx(2.0 / 3));

    // No object map: no per-object rows. With one: pixels 0, 1 and 4 are the
    // "ball" (4 is unsteady, so not counted), the rest the "wall".
    CHECK(c.objects.empty());
    t.objects = {"ball", "wall"};
    t.object = image_buffer<std::uint8_t>(4, 2, std::uint8_t{2});
    t.object.pixels[0] = t.object.pixels[1] = t.object.pixels[4] = 1;
    t.velocity_mps.pixels[0] = t.velocity_mps.pixels[1] = 3.0f;
    const truth_comparison per = compare(r, t);
    REQUIRE(per.objects.size() == 2);
    CHECK(per.objects[0].name == "ball");
    CHECK(per.objects[0].truth_pixels == 2);
    CHECK(per.objects[0].valid_pixels == 2);
    CHECK(per.objects[0].truth_median_velocity_mps == doctest::Approx(3.0));
    CHECK(per.objects[0].estimate_median_velocity_mps == doctest::Approx(0.0)); // (1 + -1) / 2
    CHECK(per.objects[0].velocity.rmse == doctest::Approx(std::sqrt((4.0 + 16) / 2)));
    CHECK(per.objects[1].truth_pixels == 2); // pixels 2, 3 (5, 6 unsteady, 7 no surface)
    CHECK(per.objects[1].velocity.rmse == doctest::Approx(std::sqrt((4.0 + 0) / 2)));
    const std::string per_text = format_report(capture_meta{}, r, &per);
    CHECK(per_text.find("per object, over its steady pixels") != std::string::npos);
    {
        // The ball's row, field by field: name, valid / pixels, true and
        // estimated median velocity, median |e|, RMSE, median sigma.
        const auto at = per_text.find("    ball ");
        REQUIRE(at != std::string::npos);
        std::istringstream row(per_text.substr(at, per_text.find('\n', at) - at));
        std::string name, valid, slash, total;
        double true_v = 0, est_v = 0, med = 0, rmse = 0, sigma = 0;
        row >> name >> valid >> slash >> total >> true_v >> est_v >> med >> rmse >> sigma;
        CHECK(name == "ball");
        CHECK(valid + slash + total == "2/2");
        CHECK(true_v == doctest::Approx(3.0));
        CHECK(est_v == doctest::Approx(0.0));
        CHECK(med == doctest::Approx(3.0));
        CHECK(rmse == doctest::Approx(std::sqrt(10.0)).epsilon(1e-3));
        CHECK(sigma == doctest::Approx(1.0));
    }
    t.objects.clear();
    t.object = {};

    // The same maps without the mask: every pixel with a surface is steady.
    const truth_comparison all = compare(r, static_cast<const velocity_depth_maps&>(t));
    CHECK(all.truth_pixels == 7);
    CHECK(all.valid_pixels == 6);
    CHECK(all.unsteady.truth_pixels == 0);
    CHECK(std::isnan(all.unsteady.velocity.rmse));

    // A mask of another size is refused, naming it.
    scene_truth bad = t;
    bad.unsteady = image_buffer<std::uint8_t>(3, 2, std::uint8_t{0});
    CHECK_THROWS_WITH_AS(compare(r, bad), doctest::Contains("unsteady-pixel map is 3 x 2"),
                         domain_error);

    const std::string text = format_report(capture_meta{}, r, &c);
    CHECK(text.find("steady pixels (one surface throughout the capture): 4 valid of 4 (100.0 %)") !=
          std::string::npos);
    CHECK(text.find("unsteady pixels (an edge crosses them during the capture; the truth is at "
                    "the reference time): 2 valid of 3 (66.7 %)") != std::string::npos);
    CHECK(text.find("median sigma") != std::string::npos);
    CHECK(text.find("valid pixels: 7 of 8 (all pixels); invalid: ambiguous 1") !=
          std::string::npos);
}

TEST_CASE("noise check: the speeds present are recovered from a noisy map, and the flag follows") {
    // True speeds +-s (RMS s) on a W x H map, estimates v + N(0, sigma).
    const int W = 200, H = 200;
    std::mt19937_64 rng(7);
    for (const auto& [sigma, s, limited] :
         {std::tuple{10.0, 3.0, true}, std::tuple{1.0, 3.0, false}, std::tuple{5.0, 0.0, true},
          std::tuple{2.0, 20.0, false}}) {
        CAPTURE(sigma);
        CAPTURE(s);
        reconstruction r = blank(W, H);
        std::normal_distribution<double> noise(0.0, sigma);
        for (std::size_t i = 0; i < r.velocity_mps.pixels.size(); ++i) {
            r.velocity_mps.pixels[i] = static_cast<float>((i % 2 ? s : -s) + noise(rng));
            r.velocity_sigma_mps.pixels[i] = static_cast<float>(sigma);
        }
        // Pixels the check must skip: invalid, and an infinite sigma.
        r.reason.pixels[0] = pixel_reason::low_signal;
        r.velocity_mps.pixels[0] = 1e6f;
        r.velocity_sigma_mps.pixels[1] = std::numeric_limits<float>::infinity();
        const velocity_noise_report n = assess_velocity_noise(r);
        const double count = static_cast<double>(W) * H - 2;
        CHECK(n.pixels == static_cast<std::size_t>(count));
        CHECK(n.median_sigma_mps == doctest::Approx(sigma).epsilon(1e-6));
        CHECK(n.noise_limited == limited);
        // mean(v^2 - sigma^2) estimates s^2 with a standard error of
        // sqrt(2 sigma^4 + 4 sigma^2 s^2 / n); allow 4 of them.
        const double se = std::sqrt((2 * std::pow(sigma, 4) + 4 * sigma * sigma * s * s) / count);
        const double est2 = n.speed_rms_mps * n.speed_rms_mps;
        CHECK(est2 <= s * s + 4 * se);
        if (s * s > 4 * se) CHECK(est2 >= s * s - 4 * se);
        CHECK(n.resolution_mps == doctest::Approx(std::pow(2.0 / count, 0.25) * sigma));
        if (s == 0.0) CHECK(n.speed_rms_mps < n.resolution_mps * 4);
        const std::string w = noise_limited_warning(n);
        CHECK(w.find("over the " + std::to_string(n.pixels) + " valid pixels") !=
              std::string::npos);
    }
}

TEST_CASE("report: std(z) far from 1 is explained where it happens") {
    const int W = 10, H = 10;
    scene_truth t;
    t.velocity_mps = image_buffer<float>(W, H, 0.0f);
    t.depth_m = image_buffer<float>(W, H, 1.0f);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> unit(0.0, 1.0);
    // Pinned: errors of 1e-8 with a predicted sigma of 1 (std(z) ~ 1e-8).
    reconstruction pinned = blank(W, H);
    for (auto& v : pinned.velocity_mps.pixels)
        v = 1e-8f;
    // Right: errors drawn with the predicted sigma (std(z) ~ 1).
    reconstruction right = blank(W, H);
    for (auto& v : right.velocity_mps.pixels)
        v = static_cast<float>(unit(rng));
    // Under-predicted: errors 10x the predicted sigma.
    reconstruction under = blank(W, H);
    for (auto& v : under.velocity_mps.pixels)
        v = static_cast<float>(10 * unit(rng));
    for (auto* r : {&pinned, &right, &under})
        for (std::size_t i = 0; i < r->depth_m.pixels.size(); ++i)
            r->depth_m.pixels[i] = static_cast<float>(1.0 + 0.01 * unit(rng));
    auto text = [&](const reconstruction& r) {
        const truth_comparison c = compare(r, t);
        return format_report(capture_meta{}, r, &c);
    };
    const std::string a = text(pinned), b = text(right), c = text(under);
    CHECK(a.find("note: the velocity errors are far below the predicted sigma") !=
          std::string::npos);
    CHECK(b.find("note:") == std::string::npos);
    CHECK(c.find("note: the velocity errors exceed the predicted sigma") != std::string::npos);
    // Depth errors drawn with sigma 0.01: no note about depth anywhere.
    for (const auto* s : {&a, &b, &c})
        CHECK(s->find("note: the depth") == std::string::npos);
}
