#pragma once
// Denoising of velocity maps (the paper's Sec. 5, "Denoising", Fig. 9: "a
// binning-based non-local means-type denoiser"). A raw velocity map is noisy
// by nature (model.md, "The physical limit": ~15 m/s per pixel at 1e5
// electrons), and its noise is not uniform: sigma_v ~ 1 / amplitude, so the
// amplitude image gives every pixel its inverse variance w = (a / a_ref)^2.
//
// The pipeline, each stage in the inverse-variance form of nlm.hpp:
//  1. weights w from the amplitude (1 without it), the noise sigma at a_ref
//     given or estimated (noise.hpp), a_ref the median amplitude;
//  2. binning: b x b blocks averaged with weights w (block weight sum w), so
//     the binned map has b^2 times the precision of a pixel;
//  3. pilot: non-local means on the binned map (search radius ceil(R / b)),
//     patches compared on the binned velocities (and the blocks' mean depths);
//  4. guided pass at full resolution: every raw pixel is averaged with the
//     raw pixels of its search window, with similarities computed on the
//     pilot (each block's value and propagated variance, at its pixels) and
//     the depth guide's range kernel. The pilot decides who is alike, with
//     the noise of a binned, filtered map; the average stays at the sensor's
//     resolution, so an edge through a block is not smeared over the block.
// Pixels with a non-finite velocity, or a non-positive or non-finite
// amplitude, are not used and are copied to the output unchanged (NaN stays
// NaN). The input is never modified; the result is deterministic.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/view.hpp"
#include "nlm.hpp"
#include "noise.hpp"

namespace dtof {

struct velocity_denoise_options {
    int bin = 2;                  ///< b: b x b binning for the pilot (1: pilot at full resolution)
    int patch_radius = 1;         ///< patches of (2 r + 1)^2 pixels
    int search_radius = 7;        ///< search windows of (2 R + 1)^2 pixels (full resolution)
    double strength = 1.4;        ///< h / sigma of the pilot pass
    double guided_strength = 2.8; ///< h / sigma of the full-resolution guided pass
    bool guided_pass = true;      ///< false: return the pilot, upsampled by replication
    /// Velocity noise std [m/s] at the reference amplitude; 0: estimated from the map.
    double noise_sigma = 0.0;
    /// h_z [m] of the depth guide: patches whose depths differ by a few h_z are
    /// not alike. Above the depth noise, below the separation of objects.
    double depth_scale_m = 0.1;
};

/// Optional guides, each the size of the velocity map (empty: not used).
struct velocity_guides {
    image_view<const float> amplitude{}; ///< any unit; velocity noise ~ 1 / amplitude
    image_view<const float> depth{};     ///< [m]; NaN where unknown
};

struct denoised_velocity {
    image_buffer<float> velocity;
    double noise_sigma = 0.0;         ///< used [m/s], at the reference amplitude
    double reference_amplitude = 1.0; ///< median amplitude of the used pixels (1 without amplitude)
};

namespace detail {

inline double median_of(std::vector<double> v) {
    if (v.empty()) return 0.0;
    auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
}

inline void check_velocity_options(const velocity_denoise_options& o) {
    auto bad = [](const std::string& what) { throw domain_error("denoise_velocity: " + what); };
    if (o.bin < 1) bad("bin = " + std::to_string(o.bin) + "; expected 1 or more");
    if (o.patch_radius < 0)
        bad("patch_radius = " + std::to_string(o.patch_radius) + "; expected >= 0");
    if (o.search_radius < 1)
        bad("search_radius = " + std::to_string(o.search_radius) + "; expected >= 1");
    if (!(o.strength > 0) || !std::isfinite(o.strength))
        bad("strength = " + std::to_string(o.strength) + "; expected a positive number");
    if (!(o.guided_strength > 0) || !std::isfinite(o.guided_strength))
        bad("guided_strength = " + std::to_string(o.guided_strength) +
            "; expected a positive number");
    if (!(o.noise_sigma >= 0) || !std::isfinite(o.noise_sigma))
        bad("noise_sigma = " + std::to_string(o.noise_sigma) + " m/s; expected >= 0 (0: estimate)");
    if (!(o.depth_scale_m > 0) || !std::isfinite(o.depth_scale_m))
        bad("depth_scale_m = " + std::to_string(o.depth_scale_m) +
            " m; expected a positive number");
}

/// b x b inverse-variance binning of `full` (value, weight; variance set from sigma2).
inline nlm_plane bin_plane(const nlm_plane& full, int b, double sigma2) {
    const int bw = (full.width() + b - 1) / b, bh = (full.height() + b - 1) / b;
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    nlm_plane out{image_buffer<float>(bw, bh, nan), image_buffer<float>(bw, bh, nan),
                  image_buffer<float>(bw, bh, 0.0f)};
    image_buffer<double> sum(bw, bh, 0.0), weight(bw, bh, 0.0);
    for (int y = 0; y < full.height(); ++y)
        for (int x = 0; x < full.width(); ++x) {
            const double wi = full.weight(x, y);
            if (!(wi > 0)) continue;
            sum(x / b, y / b) += wi * full.value(x, y);
            weight(x / b, y / b) += wi;
        }
    for (std::size_t k = 0; k < out.size(); ++k)
        if (weight.pixels[k] > 0) {
            out.value.pixels[k] = static_cast<float>(sum.pixels[k] / weight.pixels[k]);
            out.variance.pixels[k] = static_cast<float>(sigma2 / weight.pixels[k]);
            out.weight.pixels[k] = static_cast<float>(weight.pixels[k]);
        }
    return out;
}

/// Plain b x b mean of a guide over its finite pixels.
inline nlm_plane bin_guide(const nlm_plane& full, int b) {
    const int bw = (full.width() + b - 1) / b, bh = (full.height() + b - 1) / b;
    nlm_plane out;
    out.value = image_buffer<float>(bw, bh, std::numeric_limits<float>::quiet_NaN());
    image_buffer<double> sum(bw, bh, 0.0), count(bw, bh, 0.0);
    for (int y = 0; y < full.height(); ++y)
        for (int x = 0; x < full.width(); ++x) {
            const double z = full.value(x, y);
            if (!std::isfinite(z)) continue;
            sum(x / b, y / b) += z;
            count(x / b, y / b) += 1.0;
        }
    for (std::size_t k = 0; k < out.size(); ++k)
        if (count.pixels[k] > 0)
            out.value.pixels[k] = static_cast<float>(sum.pixels[k] / count.pixels[k]);
    return out;
}

} // namespace detail

/// Denoises a velocity map [m/s] (see the file comment for the method) with
/// `threads` threads (0: one per core); the result is the same for any count.
inline denoised_velocity denoise_velocity(image_view<const float> velocity,
                                          const velocity_guides& guides = {},
                                          const velocity_denoise_options& options = {},
                                          int threads = 1) {
    require_valid(velocity, "denoise_velocity: velocity");
    if (!guides.amplitude.empty() || guides.amplitude.data != nullptr)
        require_same_size(velocity, "denoise_velocity: velocity", guides.amplitude,
                          "amplitude guide");
    if (!guides.depth.empty() || guides.depth.data != nullptr)
        require_same_size(velocity, "denoise_velocity: velocity", guides.depth, "depth guide");
    detail::check_velocity_options(options);
    threads = detail::thread_count(threads);

    const int w = velocity.width, h = velocity.height;
    denoised_velocity result;
    result.velocity = image_buffer<float>(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            result.velocity(x, y) = velocity(x, y);
    if (velocity.empty()) return result;

    const std::size_t n = velocity.pixel_count();
    // 1. weights and noise level
    const bool use_amplitude = !guides.amplitude.empty();
    std::vector<double> amplitudes;
    if (use_amplitude) {
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const double a = guides.amplitude(x, y);
                if (std::isfinite(velocity(x, y)) && a > 0 && std::isfinite(a))
                    amplitudes.push_back(a);
            }
        result.reference_amplitude = detail::median_of(amplitudes);
        if (!(result.reference_amplitude > 0)) return result; // no usable pixel
    }
    detail::nlm_plane raw;
    raw.value = image_buffer<float>(w, h);
    raw.weight = image_buffer<float>(w, h, 0.0f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float v = velocity(x, y);
            raw.value(x, y) = v;
            if (!std::isfinite(v)) continue;
            if (use_amplitude) {
                const double a = guides.amplitude(x, y);
                if (a > 0 && std::isfinite(a)) {
                    const double r = a / result.reference_amplitude;
                    raw.weight(x, y) = static_cast<float>(r * r);
                }
            } else {
                raw.weight(x, y) = 1.0f;
            }
        }
    result.noise_sigma = options.noise_sigma > 0
                             ? options.noise_sigma
                             : detail::noise_sigma_of(velocity, raw.weight.pixels);
    if (!(result.noise_sigma > 0))
        return result; // noise-free (or too small to tell): nothing to remove
    const double sigma2 = result.noise_sigma * result.noise_sigma;
    raw.variance = image_buffer<float>(w, h);
    for (std::size_t i = 0; i < n; ++i)
        raw.variance.pixels[i] =
            raw.weight.pixels[i] > 0 ? static_cast<float>(sigma2 / raw.weight.pixels[i]) : 0.0f;

    // depth guide
    detail::nlm_plane depth;
    const bool use_depth = !guides.depth.empty();
    if (use_depth) {
        depth.value = image_buffer<float>(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                depth.value(x, y) = guides.depth(x, y);
    }

    // 2-3. binning and pilot
    const int b = options.bin;
    detail::nlm_plane pilot;
    detail::nlm_pass_settings pilot_settings{
        options.patch_radius,  (options.search_radius + b - 1) / b,
        options.strength,      sigma2,
        options.depth_scale_m, true};
    if (b == 1) {
        detail::nlm_pass(raw, raw, use_depth ? &depth : nullptr, pilot_settings, pilot, threads);
    } else {
        const auto binned = detail::bin_plane(raw, b, sigma2);
        detail::nlm_plane binned_depth;
        if (use_depth) binned_depth = detail::bin_guide(depth, b);
        detail::nlm_plane small;
        detail::nlm_pass(binned, binned, use_depth ? &binned_depth : nullptr, pilot_settings, small,
                         threads);
        pilot.value = image_buffer<float>(w, h);
        pilot.variance = image_buffer<float>(w, h);
        pilot.weight = raw.weight;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                pilot.value(x, y) = small.value(x / b, y / b);
                pilot.variance(x, y) = small.variance(x / b, y / b);
            }
    }

    // 4. guided pass at full resolution
    detail::nlm_plane final_plane;
    if (options.guided_pass) {
        detail::nlm_pass_settings guided{
            options.patch_radius,    options.search_radius,
            options.guided_strength, sigma2,
            options.depth_scale_m,   false}; // the last pass: its variance is not used
        detail::nlm_pass(raw, pilot, use_depth ? &depth : nullptr, guided, final_plane, threads);
    }
    const detail::nlm_plane& out = options.guided_pass ? final_plane : pilot;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            if (raw.weight(x, y) > 0) result.velocity(x, y) = out.value(x, y);
    return result;
}

/// Noise std [m/s] of a velocity map at the median amplitude, with
/// sigma_v ~ 1 / amplitude (noise.hpp).
inline double estimate_velocity_noise(image_view<const float> velocity,
                                      image_view<const float> amplitude) {
    require_same_size(velocity, "estimate_velocity_noise: velocity", amplitude, "amplitude");
    std::vector<double> amplitudes;
    for (int y = 0; y < velocity.height; ++y)
        for (int x = 0; x < velocity.width; ++x)
            if (std::isfinite(velocity(x, y)) && amplitude(x, y) > 0 &&
                std::isfinite(amplitude(x, y)))
                amplitudes.push_back(amplitude(x, y));
    const double ref = detail::median_of(amplitudes);
    std::vector<double> weight(velocity.pixel_count(), 0.0);
    for (int y = 0; y < velocity.height; ++y)
        for (int x = 0; x < velocity.width; ++x) {
            const double a = amplitude(x, y);
            if (std::isfinite(velocity(x, y)) && a > 0 && std::isfinite(a))
                weight[static_cast<std::size_t>(y) * static_cast<std::size_t>(velocity.width) +
                       static_cast<std::size_t>(x)] = (a / ref) * (a / ref);
        }
    return detail::noise_sigma_of(velocity, weight);
}

} // namespace dtof
