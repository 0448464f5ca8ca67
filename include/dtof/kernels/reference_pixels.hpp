#pragma once
// Scalar double-precision reference of every pixel kernel, one pixel at a
// time, written with the closed forms of dtof/estimate (ratio.hpp, phase.hpp,
// quadrature.hpp) and std:: maths; and reference::run<K>, any kernel
// descriptor's reference over whole frames. The frame functions of the
// library's kernels are in reference.hpp. Same inputs, options, outputs and reason
// rules as the vector kernels; it is what they are tested and benchmarked
// against.
//
// Like the kernels it inverts the difference-term ratio, dw = -r D / (1 - r):
// the sum-frequency terms, which dtof::velocity_of_ratio also removes, shift
// r by a relative 1 / (k + l) (1.1e-5 at 30 MHz, 1.5 ms), far below the
// per-pixel noise, and removing them needs the capture's timing.
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "../core/plan.hpp"
#include "../estimate/phase.hpp"
#include "../estimate/quadrature.hpp"
#include "../estimate/ratio.hpp"
#include "detail/prepare.hpp"
#include "kernel.hpp"
#include "maps.hpp"
#include "reason.hpp"

namespace dtof::kernels::reference {

/// One pixel's results as computed, and why it is invalid (reason != 0); the
/// frame functions write NaN for such pixels, as the kernels do.
struct pixel_result {
    double velocity = 0.0, phase = 0.0, depth = 0.0, magnitude = 0.0, amplitude = 0.0;
    double tested_magnitude = 0.0; ///< what min_magnitude_e is compared with
    std::uint8_t reason = kernels::reason::none;
};

/// The checks common to every estimator: sample conversion, saturation, finiteness.
template <class Sample, std::size_t N>
struct samples {
    double e[N];
    bool saturated = false;
    bool not_finite = false;
    double no_signal_e; ///< the kernels' no_signal_below, in electrons
    samples(const Sample (&s)[N], bool masked, const pixel_options& opt) {
        saturated = masked;
        no_signal_e = static_cast<double>(kernels::detail::no_signal_below) * opt.gain_e_per_dn;
        for (std::size_t i = 0; i < N; ++i) {
            if constexpr (std::is_same_v<Sample, std::uint16_t>)
                saturated = saturated || s[i] >= opt.saturation_dn;
            else
                not_finite = not_finite || !std::isfinite(s[i]) ||
                             std::fabs(s[i]) > kernels::detail::largest_sample;
            e[i] = static_cast<double>(opt.gain_e_per_dn) *
                   (static_cast<double>(s[i]) - static_cast<double>(opt.offset_dn));
        }
    }
};

inline std::uint8_t combine(bool zero, bool low, bool saturated, bool out_of_range,
                            bool not_finite) {
    std::uint8_t r = reason::none;
    if (zero) r |= reason::zero_signal;
    if (low) r |= reason::low_amplitude;
    if (saturated) r |= reason::saturated;
    if (out_of_range && !not_finite) r |= reason::out_of_range;
    if (not_finite) r |= reason::not_finite;
    return r;
}

inline bool speed_out_of_range(double r, double v, const pixel_options& opt) {
    return r >= 1.0 || !(std::fabs(v) <= static_cast<double>(opt.max_speed_mps));
}

inline pixel_result invalidate(pixel_result p) {
    if (p.reason != reason::none) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        p.velocity = p.phase = p.depth = p.magnitude = p.amplitude = nan;
    }
    return p;
}

/// v of a ratio by the difference-term inversion.
inline double velocity_of_difference_ratio(const frequency_plan& plan, double r) {
    return plan.velocity_of_shift(doppler_shift_of_ratio(plan, r));
}

/// (a) h / m -> v, exact inversion.
template <class Sample>
pixel_result ratio_pixel(const frequency_plan& plan, Sample h, Sample m, bool masked,
                         const pixel_options& opt) {
    const samples<Sample, 2> s({h, m}, masked, opt);
    pixel_result p;
    const double mag = std::fabs(s.e[1]);
    const bool zero = mag < s.no_signal_e;
    const bool low = !zero && mag < opt.min_magnitude_e;
    const double r = zero ? 0.0 : heterodyne_ratio(s.e[0], s.e[1]);
    p.velocity = velocity_of_difference_ratio(plan, r);
    p.magnitude = p.tested_magnitude = mag;
    p.reason = combine(zero, low, s.saturated, !zero && speed_out_of_range(r, p.velocity, opt),
                       s.not_finite);
    return p;
}

/// (b) m0, m90 -> phase at the midpoint, depth, magnitude.
template <class Sample>
pixel_result phase_pixel(const frequency_plan& plan, Sample m0, Sample m90, bool masked,
                         const pixel_options& opt) {
    const samples<Sample, 2> s({m0, m90}, masked, opt);
    pixel_result p;
    const auto q = homodyne_phase(s.e[0], s.e[1]);
    const bool zero = q.magnitude < s.no_signal_e;
    const bool low = !zero && q.magnitude < opt.min_magnitude_e;
    p.phase = q.phase_rad;
    p.depth = depth_of_phase(plan, q.phase_rad);
    p.magnitude = p.tested_magnitude = q.magnitude;
    p.reason = combine(zero, low, s.saturated, false, s.not_finite);
    return p;
}

/// (c) quadrature ratio Re(H conj M) / |M|^2 -> v; phase, depth, |M| from M.
template <class Sample>
pixel_result quadrature_pixel(const frequency_plan& plan, Sample h0, Sample h90, Sample m0,
                              Sample m90, bool masked, const pixel_options& opt) {
    const samples<Sample, 4> s({h0, h90, m0, m90}, masked, opt);
    pixel_result p;
    const double mm = s.e[2] * s.e[2] + s.e[3] * s.e[3];
    const double mag = std::sqrt(mm);
    const bool zero = mag < s.no_signal_e;
    const bool low = !zero && mag < opt.min_magnitude_e;
    const double r = zero ? 0.0 : quadrature_ratio(s.e[0], s.e[1], s.e[2], s.e[3]);
    p.velocity = velocity_of_difference_ratio(plan, r);
    const auto q = homodyne_phase(s.e[2], s.e[3]);
    p.phase = q.phase_rad;
    p.depth = depth_of_phase(plan, q.phase_rad);
    p.magnitude = p.tested_magnitude = mag;
    p.reason = combine(zero, low, s.saturated, !zero && speed_out_of_range(r, p.velocity, opt),
                       s.not_finite);
    return p;
}

/// (d) velocity-corrected depth: phase moved to t_ref by dw (t_mid - t_ref),
/// amplitude = |M| / (T sinc(dw T / 2) / 2). Quadrature: h90 is used and r is
/// the quadrature ratio; otherwise r = h0 / m0 (3 subframes).
template <class Sample>
pixel_result corrected_pixel(const frequency_plan& plan, bool quadrature, Sample h0, Sample h90,
                             Sample m0, Sample m90, double mid_minus_ref_s, bool masked,
                             const pixel_options& opt) {
    const samples<Sample, 4> s({h0, quadrature ? h90 : Sample(0), m0, m90}, masked, opt);
    pixel_result p;
    const double magnitude = std::hypot(s.e[2], s.e[3]);
    const double denominator = quadrature ? magnitude : std::fabs(s.e[2]);
    const bool zero = denominator < s.no_signal_e;
    const bool low = !zero && denominator < opt.min_magnitude_e;
    const double r =
        zero ? 0.0
             : (quadrature ? quadrature_ratio(s.e[0], s.e[1], s.e[2], s.e[3]) : s.e[0] / s.e[2]);
    const double dw = doppler_shift_of_ratio(plan, r);
    p.velocity = plan.velocity_of_shift(dw);
    const auto q = homodyne_phase(s.e[2], s.e[3]);
    p.phase = phase_at(q.phase_rad, dw, mid_minus_ref_s, 0.0);
    p.depth = depth_of_phase(plan, p.phase);
    p.magnitude = magnitude;
    p.tested_magnitude = denominator;
    p.amplitude = amplitude_of_magnitude(plan, magnitude, dw);
    const bool beyond_lobe = !(std::fabs(0.5 * dw * plan.exposure_s()) < pi);
    p.reason =
        combine(zero, low, s.saturated,
                !zero && (speed_out_of_range(r, p.velocity, opt) || beyond_lobe), s.not_finite);
    return p;
}

// ---- whole frames of any kernel descriptor ------------------------------------------------------

namespace detail {
template <class T>
void put(const image_view<T>& v, int x, int y, double value) {
    if (v.data) v(x, y) = static_cast<T>(value);
}
inline bool masked(const pixel_options& opt, int x, int y) {
    return opt.saturation_mask.data && opt.saturation_mask(x, y) != 0;
}
} // namespace detail

/// Kernel K's reference over a frame, with the kernel's checks: every output
/// map gets its reference_outputs field (NaN where the pixel is invalid), the
/// reason mask the reason.
template <class K, class Planes>
void run(const frequency_plan& plan, const Planes& in, const typename K::maps& out,
         const pixel_options& opt = {}, const kernel_arguments<K>& args = {}) {
    using Sample = sample_of_t<Planes>;
    const auto job = make_row_job<K>(in, out, opt, 1, args);
    const auto views = K::inputs(in);
    const auto maps = K::outputs(out);
    for (int y = 0; y < job.height; ++y)
        for (int x = 0; x < job.width; ++x) {
            std::array<Sample, kernel_inputs<K>> s;
            for (std::size_t i = 0; i < s.size(); ++i)
                s[i] = views[i](x, y);
            const pixel_result p =
                invalidate(K::reference(plan, s, detail::masked(opt, x, y), opt, args));
            for (std::size_t o = 0; o < maps.size(); ++o)
                detail::put(maps[o], x, y, p.*K::reference_outputs[o]);
            detail::put(out.reason, x, y, p.reason);
        }
}

} // namespace dtof::kernels::reference
