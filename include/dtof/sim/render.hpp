#pragma once
// The capture renderer: for every raw sample, the layout policy says which
// subframe it carries and where on the sensor-0 grid it looks; the scene is
// evaluated at that subframe's start time (objects move between subframes),
// each of the pixel's N x N rays gives the path length L and its rate L' (the
// motion is linear within one exposure, model.md), the exact forward model
// gives the expected bucket contents, and the sensor adds its noise. The
// device's rig (rig.hpp) supplies what the capture does not describe: the
// true waveforms, the real exposure, each pixel's reference delay and gain.
//
// Radiometry: a Lambertian surface of albedo rho at distance d from the
// source, lit at incidence angle i, sends a pixel
//     QE * photons_per_s_at_1m * rho * cos(i) / d^2   photo-electrons per second
// (the camera-side fall-off cancels against the growing footprint of the
// pixel), plus QE * ambient_photons_per_s * rho of ambient light. No shadows.
//
// Ground truth is given on the sensor-0 grid at meta.reference_time_s:
// range along the pixel's ray [m], radial velocity -ds/dt [m/s, towards the
// camera positive], and the amplitude a [electrons per second] such that the
// capture's nominal model (unit fundamentals) predicts A - B; averages over
// the pixel's rays weighted by their amplitude, NaN where the rays do not all
// meet the same smooth surface at the reference time (mixed pixels at edges)
// or meet none. A pixel whose rays meet another surface, or none, at any
// subframe's start is marked unsteady (scene_truth::unsteady): an edge crosses
// it during the capture, so no estimate from those subframes has its value.
// scene_truth::object says which object each pixel sees at the reference time.
#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "../core/capture.hpp"
#include "../core/maps.hpp"
#include "../layout/concept.hpp"
#include "../model/forward.hpp"
#include "camera.hpp"
#include "random.hpp"
#include "rig.hpp"
#include "scene.hpp"
#include "sensor.hpp"

namespace dtof::sim {

struct render_options {
    int supersampling = 1;  ///< N: N x N rays per pixel (edges give mixed pixels)
    bool noise = true;      ///< false: exact expected bucket contents
    std::uint64_t seed = 1; ///< noise seed (same seed, same capture)
    bool intensity = true;  ///< also record A + B per sample
    /// Called with the fraction done, now and then; may be empty.
    std::function<void(double)> progress;
};

/// Ground truth maps, float32 [height][width] row-major, and the unsteady
/// pixels (see the header comment). Kept as a name; the type is
/// dtof::scene_truth.
using ground_truth = scene_truth;

struct simulation {
    capture cap;
    ground_truth truth;
};

/// The camera, sensor and light that render a capture, and the rig's hidden
/// physics (rig.hpp; default: nothing hidden).
struct device {
    camera_model camera;
    sensor_model sensor;
    illumination_model light;
    rig hidden{};
};

namespace detail {

inline harmonic_series scaled_series(const std::vector<harmonic>& nominal, double scale,
                                     double offset) {
    harmonic_series s;
    s.offset = offset;
    for (const auto& h : nominal)
        s.coefficients.push_back({h.amplitude * scale, h.phase_rad});
    return s;
}

/// Offsets of the N x N rays inside a pixel, in pixel units about its centre.
inline std::vector<double> ray_offsets(int n) {
    std::vector<double> o;
    for (int i = 0; i < n; ++i)
        o.push_back((i + 0.5) / n - 0.5);
    return o;
}

struct ray_light {
    bool hit = false;
    int surface = -1;
    double photo_rate = 0.0;   ///< photo-electrons per second (DC of the light), this ray's share
    double ambient_rate = 0.0; ///< ambient photo-electrons per second, this ray's share
    double range_m = 0.0;
    double range_rate = 0.0;
    optical_path path{};
};

inline ray_light light_of_ray(const scene& sc, const device& dev, const vec3& n, double t,
                              double weight) {
    ray_light r;
    const auto h = sc.trace(n, t);
    if (!h) return r;
    r.hit = true;
    r.surface = h->surface_id();
    r.range_m = h->hit.range_m;
    r.range_rate = h->hit.range_rate_mps;
    r.path = path_of(dev.camera, n, h->hit.range_m, h->hit.range_rate_mps);
    const vec3 p = n * h->hit.range_m;
    const vec3 to_source = dev.camera.source - p;
    const double d = norm(to_source);
    const double cos_i = std::fabs(dot(h->hit.normal, to_source)) / d;
    const double qe = dev.sensor.quantum_efficiency;
    const double falloff = dev.light.inverse_square_falloff ? 1.0 / (d * d) : 1.0;
    r.photo_rate = weight * qe * dev.light.photons_per_s_at_1m * h->hit.albedo * cos_i * falloff;
    r.ambient_rate = weight * qe * dev.light.ambient_photons_per_s * h->hit.albedo;
    return r;
}

} // namespace detail

/// The ground truth of `sc` seen by `dev` at time t (see the header comment).
/// `unsteady` marks the pixels whose rays do not all meet the surface they
/// meet at t at each of the times `steady_over` (the subframes' starts); it is
/// empty when `steady_over` is.
inline ground_truth render_truth(const scene& sc, const device& dev, const capture_meta& meta,
                                 double t, int supersampling = 1,
                                 const std::vector<double>& steady_over = {}) {
    const int N = std::max(1, supersampling);
    const auto offs = detail::ray_offsets(N);
    const double weight = 1.0 / (N * N);
    const double contrast = dev.light.modulation_depth * dev.sensor.demodulation_contrast;
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    ground_truth g;
    g.velocity_mps = image_buffer<float>(meta.width, meta.height, nan);
    g.depth_m = image_buffer<float>(meta.width, meta.height, nan);
    g.amplitude = image_buffer<float>(meta.width, meta.height, nan);
    if (!steady_over.empty())
        g.unsteady = image_buffer<std::uint8_t>(meta.width, meta.height, std::uint8_t{0});
    if (sc.objects.size() > 255)
        throw domain_error("render_truth: " + std::to_string(sc.objects.size()) +
                           " objects; the truth's object map holds at most 255");
    g.object = image_buffer<std::uint8_t>(meta.width, meta.height, std::uint8_t{0});
    for (const auto& o : sc.objects)
        g.objects.push_back(o.name);
    for (int y = 0; y < meta.height; ++y)
        for (int x = 0; x < meta.width; ++x) {
            double wsum = 0.0, range = 0.0, rate = 0.0;
            int surface = -2;
            bool pure = true, steady = true;
            for (double dv : offs)
                for (double du : offs) {
                    const vec3 n = dev.camera.ray(x + du, y + dv);
                    const auto r = detail::light_of_ray(sc, dev, n, t, weight);
                    if (!r.hit || (surface != -2 && r.surface != surface)) pure = false;
                    surface = r.surface;
                    wsum += r.photo_rate;
                    range += r.photo_rate * r.range_m;
                    rate += r.photo_rate * r.range_rate;
                    for (double ts : steady_over) {
                        if (!pure || !steady) break;
                        const auto h = sc.trace(n, ts);
                        if (!h || h->surface_id() != surface) steady = false;
                    }
                }
            if (!pure || !(wsum > 0.0)) continue;
            g.depth_m(x, y) = static_cast<float>(range / wsum);
            g.velocity_mps(x, y) = static_cast<float>(-rate / wsum);
            g.amplitude(x, y) = static_cast<float>(wsum * contrast);
            if (!steady) g.unsteady(x, y) = 1;
            g.object(x, y) = static_cast<std::uint8_t>(surface / 256 + 1);
        }
    return g;
}

/// What the renderer needs of a layout: the simulator side of the
/// sensor_layout concept (any_layout, chosen at run time, has it too).
template <class L>
concept forward_layout = requires(const L& layout, const capture_meta& meta, int plane,
                                  int subframe, int x, int y) {
    { layout.subframe_at(meta, plane, x, y) } -> std::same_as<int>;
    { layout.scene_position(meta, subframe, x, y) } -> std::same_as<std::array<double, 2>>;
    layout.validate(meta, plane);
};

/// Renders the raw planes of `meta` (sizes, plan, timing, harmonics, layout
/// arrangement) for scene `sc` through layout policy `layout`.
template <forward_layout Layout>
simulation render(const scene& sc, const device& dev, const capture_meta& meta,
                  const Layout& layout, const render_options& options = {}) {
    if (meta.width != dev.camera.width || meta.height != dev.camera.height)
        throw domain_error("render: the capture is " + std::to_string(meta.width) + " x " +
                           std::to_string(meta.height) + " but the camera is " +
                           std::to_string(dev.camera.width) + " x " +
                           std::to_string(dev.camera.height));
    if (options.supersampling < 1 || options.supersampling > 16)
        throw domain_error("render: supersampling " + std::to_string(options.supersampling) +
                           " must be between 1 and 16 rays per pixel side");
    const int planes = meta.plane_count();
    layout.validate(meta, planes);

    validate(dev.hidden);
    const rig& hidden = dev.hidden;
    const double T = meta.exposure_s * (1.0 + hidden.exposure_error);
    const auto& sensor_waves =
        hidden.sensor_harmonics.empty() ? meta.sensor_harmonics : hidden.sensor_harmonics;
    const auto& light_waves = hidden.illumination_harmonics.empty() ? meta.illumination_harmonics
                                                                    : hidden.illumination_harmonics;
    const measurement_model<harmonic_series, harmonic_series> model{
        meta.illumination_hz, T,
        detail::scaled_series(sensor_waves, dev.sensor.demodulation_contrast, 0.0),
        detail::scaled_series(light_waves, dev.light.modulation_depth, 1.0), 1.0};
    const image_buffer<float> delay = fixed_pattern_map(hidden, meta.width, meta.height);
    const image_buffer<float> gain = gain_map(hidden, meta.width, meta.height);

    simulation out;
    out.cap.meta = meta;
    // The sensor's noise description, as a real camera's capture would carry it.
    out.cap.meta.full_well_e = dev.sensor.capacity_e();
    out.cap.meta.read_noise_e = dev.sensor.read_noise_e;
    out.cap.meta.adc_step_e = dev.sensor.gain_e_per_dn;
    out.cap.meta.dark_current_e_per_s = dev.sensor.dark_current_e_per_s;
    out.cap.meta.noise_free = !options.noise;
    const std::size_t plane_size =
        static_cast<std::size_t>(meta.width) * static_cast<std::size_t>(meta.height);
    out.cap.raw =
        raw_planes{planes, meta.height, meta.width, std::vector<float>(plane_size * planes, 0.0f)};
    if (options.intensity)
        out.cap.intensity = raw_planes{planes, meta.height, meta.width,
                                       std::vector<float>(plane_size * planes, 0.0f)};

    const int N = options.supersampling;
    const auto offs = detail::ray_offsets(N);
    const double weight = 1.0 / (N * N);
    random_source rng(options.seed);
    random_source* noise = options.noise ? &rng : nullptr;
    const int rows_total = planes * meta.height;

    for (int p = 0; p < planes; ++p) {
        float* raw = out.cap.raw.plane(p);
        float* sum = options.intensity ? out.cap.intensity.plane(p) : nullptr;
        for (int y = 0; y < meta.height; ++y) {
            for (int x = 0; x < meta.width; ++x) {
                const int j = layout.subframe_at(meta, p, x, y);
                if (j < 0) continue; // an unmeasured sample stays 0
                const auto& sf = meta.subframes[static_cast<std::size_t>(j)];
                // The pixel's reference is f_j(t + tau_p), tau_p = delta_p / (2 pi f_g):
                // its phase psi_j becomes psi_j + 2 pi f_j tau_p (rig.hpp).
                const double delta = delay(x, y);
                const double psi =
                    delta == 0.0
                        ? sf.phase_rad
                        : sf.phase_rad + delta * (sf.sensor_frequency_hz / meta.illumination_hz);
                const exposure_window w{sf.sensor_frequency_hz, psi, sf.start_s, T};
                // The sample's footprint on the sensor-0 grid: its centre and,
                // for supersampling, the images of the pixel's unit steps.
                const auto c = layout.scene_position(meta, j, x, y);
                std::array<double, 2> ex{1.0, 0.0}, ey{0.0, 1.0};
                if (N > 1) {
                    const auto cx = layout.scene_position(meta, j, x + 1, y);
                    const auto cy = layout.scene_position(meta, j, x, y + 1);
                    ex = {cx[0] - c[0], cx[1] - c[1]};
                    ey = {cy[0] - c[0], cy[1] - c[1]};
                }
                bucket_reading expected{};
                for (double dv : offs)
                    for (double du : offs) {
                        const double u = c[0] + du * ex[0] + dv * ey[0];
                        const double v = c[1] + du * ex[1] + dv * ey[1];
                        const auto r =
                            detail::light_of_ray(sc, dev, dev.camera.ray(u, v), sf.start_s, weight);
                        if (!r.hit) continue;
                        const received_light light{r.photo_rate, r.ambient_rate, r.path.length_m,
                                                   r.path.rate_mps, sf.start_s};
                        const auto b = model.buckets(w, light);
                        expected.a += b.a;
                        expected.b += b.b;
                    }
                const double g = gain(x, y);
                expected.a *= g;
                expected.b *= g;
                const auto reading = read_buckets(dev.sensor, expected, T, noise);
                const std::size_t i = static_cast<std::size_t>(y) * meta.width + x;
                raw[i] = static_cast<float>(reading.difference_e);
                if (sum) sum[i] = static_cast<float>(reading.sum_e);
            }
            if (options.progress && (y % 16 == 15))
                options.progress(static_cast<double>(p * meta.height + y + 1) / rows_total);
        }
    }
    std::vector<double> starts;
    for (const auto& sf : meta.subframes)
        starts.push_back(sf.start_s);
    out.truth = render_truth(sc, dev, meta, meta.reference_time_s, N, starts);
    if (options.progress) options.progress(1.0);
    return out;
}

} // namespace dtof::sim
