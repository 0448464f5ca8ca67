#pragma once
// Synthetic frames for benchmarking a kernel: the four difference planes
// h0, h90, m0, m90 of a physically plausible scene (exact forward model,
// random distance, velocity and albedo per pixel, 4 % dark pixels), 64-byte
// aligned, with output maps and options to match, and the planes and maps
// structs of any kernel descriptor (inputs matched by name: heterodyne or h0,
// h90, homodyne or m0, m90; any other name takes the planes in order).
//
//   dtof::kernels::synthetic_frame<float> f(640, 480, plan);
//   dispatched::run<corrected_depth4_kernel>(plan_constants::of(plan),
//       f.planes<corrected_depth4_kernel>(), f.maps<corrected_depth4_kernel>(), f.options, ...);
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <vector>

#include <xsimd/xsimd.hpp>

#include "../core/plan.hpp"
#include "../core/view.hpp"
#include "../model/forward.hpp"
#include "kernel.hpp"
#include "maps.hpp"

namespace dtof::kernels {

template <class Sample>
class synthetic_frame {
public:
    template <class T>
    using aligned_vector = std::vector<T, xsimd::aligned_allocator<T, 64>>;

    int width, height;
    aligned_vector<Sample> in[4]; ///< h0, h90, m0, m90
    aligned_vector<float> out[4];
    aligned_vector<std::uint8_t> reason;
    /// uint16 frames: gain 0.5 e/DN, offset 32768 DN; both: |v| <= 200 m/s.
    pixel_options options;

    synthetic_frame(int w, int h, const frequency_plan& plan, unsigned seed = 42)
        : width(w), height(h) {
        const std::size_t n = std::size_t(w) * std::size_t(h);
        for (auto& p : in)
            p.resize(n);
        for (auto& p : out)
            p.resize(n);
        reason.resize(n);
        if constexpr (std::is_same_v<Sample, std::uint16_t>) {
            options.gain_e_per_dn = 0.5f;
            options.offset_dn = 32768.0f;
        }
        options.max_speed_mps = 200.0f;
        const auto model = sinusoidal_model(plan, 2e4 / (0.5 * plan.exposure_s()));
        std::mt19937 g(seed);
        std::uniform_real_distribution<double> d(0.3, 4.6), v(-80.0, 80.0), a(0.05, 0.7),
            dark(0.0, 1.0);
        const double fh = plan.heterodyne_hz(), fg = plan.illumination_hz();
        for (std::size_t i = 0; i < n; ++i) {
            const auto light =
                received_light::colocated(dark(g) < 0.04 ? 0.0 : a(g), 0.2, d(g), v(g), 0.0);
            const double e[4] = {model.difference(model.window(fh, 0.0, 0.0), light),
                                 model.difference(model.window(fh, pi / 2, 0.0), light),
                                 model.difference(model.window(fg, 0.0, 0.0), light),
                                 model.difference(model.window(fg, pi / 2, 0.0), light)};
            for (int k = 0; k < 4; ++k) {
                if constexpr (std::is_same_v<Sample, float>)
                    in[k][i] = static_cast<float>(e[k]);
                else
                    in[k][i] = static_cast<std::uint16_t>(std::lround(e[k] / 0.5 + 32768.0));
            }
        }
    }

    /// Plane k: 0 h0, 1 h90, 2 m0, 3 m90.
    image_view<const Sample> plane(int k) const { return {in[k].data(), width, height}; }
    image_view<float> map(int k) { return {out[k].data(), width, height}; }
    image_view<std::uint8_t> reason_map() { return {reason.data(), width, height}; }

    /// Kernel K's planes struct over this frame's planes.
    template <class K>
    typename K::template planes<Sample> planes() const {
        std::array<image_view<const Sample>, kernel_inputs<K>> v;
        for (std::size_t i = 0; i < v.size(); ++i)
            v[i] = plane(role(K::input_names[i], int(i)));
        return std::apply([](auto... p) { return typename K::template planes<Sample>{p...}; },
                          v);
    }
    /// Kernel K's maps struct (its float maps in order, then the reason mask).
    template <class K>
    typename K::maps maps() {
        std::array<image_view<float>, kernel_outputs<K>> v;
        for (std::size_t o = 0; o < v.size(); ++o)
            v[o] = map(int(o));
        return std::apply([&](auto... m) { return typename K::maps{m..., reason_map()}; }, v);
    }
    /// Bytes kernel K reads and writes per pixel (inputs, float maps, reason mask).
    template <class K>
    static constexpr double bytes_per_pixel() {
        return kernel_inputs<K> * double(sizeof(Sample)) + kernel_outputs<K> * double(sizeof(float)) +
               1.0;
    }

private:
    static int role(std::string_view name, int i) {
        if (name == "h0" || name == "heterodyne") return 0;
        if (name == "h90") return 1;
        if (name == "m0" || name == "homodyne") return 2;
        if (name == "m90") return 3;
        return i % 4;
    }
};

} // namespace dtof::kernels
