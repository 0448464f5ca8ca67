#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <dtof/denoise/denoise.hpp>

#include "scene.hpp"

using namespace dtof;

namespace {

image_buffer<float> map_of(double (*f)(int, int)) {
    image_buffer<float> m(scene::width, scene::height);
    for (int y = 0; y < scene::height; ++y)
        for (int x = 0; x < scene::width; ++x)
            m(x, y) = static_cast<float>(f(x, y));
    return m;
}

// An independent linear baseline: a (2 r + 1)^2 box mean (what denoising
// without edge awareness does).
image_buffer<float> box_filter(const image_buffer<float>& v, int r) {
    image_buffer<float> out(v.width, v.height);
    for (int y = 0; y < v.height; ++y)
        for (int x = 0; x < v.width; ++x) {
            double s = 0;
            int n = 0;
            for (int j = -r; j <= r; ++j)
                for (int i = -r; i <= r; ++i) {
                    const int X = x + i, Y = y + j;
                    if (X < 0 || Y < 0 || X >= v.width || Y >= v.height) continue;
                    s += v(X, Y);
                    ++n;
                }
            out(x, y) = static_cast<float>(s / n);
        }
    return out;
}

} // namespace

TEST_CASE("denoising a piecewise-constant velocity map with uniform noise") {
    const auto noisy = scene::noisy_velocity(2.0, false, 1);
    const auto before = scene::rmse(noisy);
    const auto out = denoise_velocity(noisy.view());
    const auto after = scene::rmse(out.velocity);
    const auto box = scene::rmse(box_filter(noisy, 2));
    MESSAGE("uniform sigma 2 m/s: RMSE "
            << before.all << " -> " << after.all << " m/s (x" << before.all / after.all
            << "); interior " << after.interior << ", edge band " << after.band << " (99th pct "
            << after.band_p99 << "); 5x5 box filter: interior " << box.interior << ", band "
            << box.band << "; estimated sigma " << out.noise_sigma);
    CHECK(before.all == doctest::Approx(2.0).epsilon(0.03));
    CHECK(out.noise_sigma == doctest::Approx(2.0).epsilon(0.08)); // edges bias the MAD up a little
    CHECK(before.all / after.all > 5.0);
    CHECK(after.interior < 0.2);
    // edges: within 2 px of a discontinuity the error stays well below the raw
    // noise and far below a linear filter's smearing of the steps
    CHECK(after.band < 0.5 * before.band);
    CHECK(after.band < 0.5 * box.band);
}

TEST_CASE("amplitude-dependent noise: the amplitude guide weights by inverse variance") {
    // sigma = 2 m/s at the median amplitude, sigma ~ 1 / amplitude (0.25 .. 1.5)
    const auto amplitude = map_of(scene::amplitude);
    std::vector<double> a(amplitude.pixels.begin(), amplitude.pixels.end());
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    const double a_ref = a[a.size() / 2];
    const auto noisy = scene::noisy_velocity(2.0, true, 2, a_ref);
    const auto before = scene::rmse(noisy);
    velocity_guides guides;
    guides.amplitude = amplitude.view();
    const auto guided = denoise_velocity(noisy.view(), guides);
    const auto unguided = denoise_velocity(noisy.view());
    const auto g = scene::rmse(guided.velocity), u = scene::rmse(unguided.velocity);
    MESSAGE("amplitude-dependent noise: RMSE "
            << before.all << " -> " << g.all << " m/s with the amplitude guide (x"
            << before.all / g.all << "; band " << g.band << "), " << u.all
            << " without; estimated sigma at the median amplitude " << guided.noise_sigma);
    CHECK(guided.reference_amplitude == doctest::Approx(a_ref).epsilon(1e-6));
    CHECK(guided.noise_sigma == doctest::Approx(2.0).epsilon(0.06));
    CHECK(estimate_velocity_noise(noisy.view(), amplitude.view()) ==
          doctest::Approx(guided.noise_sigma));
    CHECK(before.all / g.all > 5.0);
    CHECK(g.all < 0.85 * u.all);
    CHECK(g.band < 0.5 * before.band);
}

TEST_CASE("the depth guide keeps velocity edges that coincide with depth edges") {
    const auto noisy = scene::noisy_velocity(2.0, false, 3);
    scene::gaussian gz(30);
    image_buffer<float> depth(scene::width, scene::height);
    for (int y = 0; y < scene::height; ++y)
        for (int x = 0; x < scene::width; ++x)
            depth(x, y) = static_cast<float>(scene::depth(x, y) + 0.005 * gz()); // 5 mm depth noise
    velocity_guides guides;
    guides.depth = depth.view();
    const auto with = scene::rmse(denoise_velocity(noisy.view(), guides).velocity);
    const auto without = scene::rmse(denoise_velocity(noisy.view()).velocity);
    MESSAGE("depth guide: edge band RMSE " << without.band << " -> " << with.band
                                           << " m/s, interior " << without.interior << " -> "
                                           << with.interior);
    CHECK(with.band < 0.7 * without.band);
    CHECK(with.interior < 1.2 * without.interior);
}

TEST_CASE("binning and the guided pass: the choices measured") {
    const auto noisy = scene::noisy_velocity(2.0, false, 4);
    velocity_denoise_options o;
    const auto full = scene::rmse(denoise_velocity(noisy.view(), {}, o).velocity);
    o.guided_pass = false;
    const auto pilot_only = scene::rmse(denoise_velocity(noisy.view(), {}, o).velocity);
    o.guided_pass = true;
    o.bin = 1;
    const auto unbinned = scene::rmse(denoise_velocity(noisy.view(), {}, o).velocity);
    MESSAGE("bin 2 + guided pass: RMSE "
            << full.all << " (band " << full.band << "); binned pilot upsampled: " << pilot_only.all
            << " (band " << pilot_only.band << "); no binning + guided pass: " << unbinned.all
            << " (band " << unbinned.band << ")");
    // the guided full-resolution pass undoes the block edges of the binned pilot
    CHECK(full.band < 0.8 * pilot_only.band);
    CHECK(full.all < pilot_only.all);
}

TEST_CASE("invalid pixels are ignored and stay NaN") {
    auto noisy = scene::noisy_velocity(2.0, false, 5);
    scene::gaussian g(50);
    std::vector<bool> invalid(noisy.pixels.size(), false);
    for (std::size_t i = 0; i < noisy.pixels.size(); ++i)
        if (g() > 2.05) invalid[i] = true; // 2 % scattered
    for (int y = 30; y < 40; ++y)
        for (int x = 20; x < 34; ++x)
            invalid[y * scene::width + x] = true; // a hole inside plane A
    for (std::size_t i = 0; i < noisy.pixels.size(); ++i)
        if (invalid[i]) noisy.pixels[i] = NAN;
    // the amplitude may also mark a pixel unusable: zero amplitude, finite velocity
    auto amplitude = map_of(scene::amplitude);
    amplitude(100, 10) = 0.0f;
    const float kept = noisy(100, 10);
    velocity_guides guides;
    guides.amplitude = amplitude.view();
    const auto out = denoise_velocity(noisy.view(), guides);
    int nan_out = 0, wrong = 0;
    for (std::size_t i = 0; i < noisy.pixels.size(); ++i) {
        const bool is_nan = std::isnan(out.velocity.pixels[i]);
        nan_out += is_nan;
        wrong += is_nan != static_cast<bool>(invalid[i]);
    }
    CHECK(wrong == 0);
    CHECK(nan_out > 140);
    CHECK(out.velocity(100, 10) == kept); // copied, not filtered
    // pixels around the hole are filtered from their valid neighbours only
    int checked = 0;
    for (int x = 20; x < 34; ++x)
        for (int y : {28, 29, 40, 41}) {
            if (invalid[y * scene::width + x]) continue;
            CHECK(std::fabs(out.velocity(x, y) - 5.0f) < 1.0f);
            ++checked;
        }
    CHECK(checked > 40);
}

TEST_CASE("a constant field is unchanged") {
    image_buffer<float> c(40, 30, 7.25f);
    c(5, 5) = NAN;
    const auto estimated = denoise_velocity(c.view()); // noise-free: sigma estimates to 0
    CHECK(estimated.noise_sigma == 0.0);
    velocity_denoise_options o;
    o.noise_sigma = 2.0; // told there is noise: every patch is alike, the mean of 7.25 is 7.25
    const auto forced = denoise_velocity(c.view(), {}, o);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
            if (x == 5 && y == 5) {
                CHECK(std::isnan(estimated.velocity(x, y)));
                CHECK(std::isnan(forced.velocity(x, y)));
                continue;
            }
            CHECK(estimated.velocity(x, y) == 7.25f);
            CHECK(std::fabs(forced.velocity(x, y) - 7.25f) <= 1e-6f * 7.25f);
        }
}

TEST_CASE("deterministic, input untouched, strided input") {
    const auto noisy = scene::noisy_velocity(2.0, false, 6);
    const auto copy = noisy;
    const auto a = denoise_velocity(noisy.view());
    const auto b = denoise_velocity(noisy.view());
    CHECK(std::memcmp(a.velocity.pixels.data(), b.velocity.pixels.data(),
                      a.velocity.pixels.size() * sizeof(float)) == 0);
    CHECK(std::memcmp(noisy.pixels.data(), copy.pixels.data(),
                      noisy.pixels.size() * sizeof(float)) == 0);
    // the same pixels inside a wider buffer (row stride 140): the same result
    std::vector<float> wide(140 * scene::height, -1e30f);
    for (int y = 0; y < scene::height; ++y)
        for (int x = 0; x < scene::width; ++x)
            wide[y * 140 + x + 5] = noisy(x, y);
    const image_view<const float> strided(wide.data() + 5, scene::width, scene::height, 140);
    const auto s = denoise_velocity(strided);
    CHECK(std::memcmp(a.velocity.pixels.data(), s.velocity.pixels.data(),
                      a.velocity.pixels.size() * sizeof(float)) == 0);
}

TEST_CASE("denoising refuses bad arguments") {
    image_buffer<float> v(10, 8, 1.0f), small(9, 8, 1.0f);
    velocity_guides g;
    g.amplitude = small.view();
    CHECK_THROWS_WITH_AS(denoise_velocity(v.view(), g), doctest::Contains("amplitude"),
                         domain_error);
    velocity_denoise_options o;
    o.bin = 0;
    CHECK_THROWS_WITH_AS(denoise_velocity(v.view(), {}, o), doctest::Contains("bin = 0"),
                         domain_error);
    o = {};
    o.strength = -1;
    CHECK_THROWS_AS(denoise_velocity(v.view(), {}, o), domain_error);
    o = {};
    o.search_radius = 0;
    CHECK_THROWS_AS(denoise_velocity(v.view(), {}, o), domain_error);
    o = {};
    o.noise_sigma = NAN;
    CHECK_THROWS_AS(denoise_velocity(v.view(), {}, o), domain_error);
    // an empty map is fine and stays empty
    CHECK(denoise_velocity(image_view<const float>{}).velocity.pixels.empty());
}
