#pragma once
// The closed forms of reconstruct() (ratio, quadrature, the paper's linear
// formula) at every pixel: per band of rows the SIMD kernel (not for the
// linear formula), then per row each pixel's reason, its amplitude in the
// model's units and its sigmas. The row loops are plain loops over arrays,
// without branches, so that the compiler vectorises them; the sigmas are
// computed in float (relative error ~1e-6, far below what a sigma means).
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <xsimd/xsimd.hpp>

#include "../core/capture.hpp"
#include "../core/parallel.hpp"
#include "../estimate/phase.hpp"
#include "../estimate/ratio.hpp"
#include "../estimate/uncertainty.hpp"
#include "../kernels/plan_constants.hpp"
#include "../kernels/reason.hpp"
#include "estimator.hpp"
#include "noise.hpp"
#include "options.hpp"
#include "reconstruction.hpp"
#include "roles.hpp"
#include "subframes.hpp"

#if defined(DTOF_HAVE_KERNELS_DISPATCH)
#include "../kernels/dispatch.hpp"
#else
#include "../kernels/pixel_kernels.hpp"
#endif

namespace dtof {

// The body differs with DTOF_HAVE_KERNELS_DISPATCH: an inline namespace per variant
// makes translation units that disagree fail to link instead of breaking the ODR.
#if defined(DTOF_HAVE_KERNELS_DISPATCH)
inline namespace with_dispatched_kernels {
#else
inline namespace with_header_only_kernels {
#endif

namespace pipeline_detail {

inline void mark_zero(std::uint8_t* __restrict flag, const std::uint8_t* __restrict v, int n) {
    for (int x = 0; x < n; ++x)
        flag[x] |= v[x] == 0 ? 1 : 0;
}
inline void mark_nonzero(std::uint8_t* __restrict flag, const std::uint8_t* __restrict v, int n) {
    for (int x = 0; x < n; ++x)
        flag[x] |= v[x] != 0 ? 1 : 0;
}
inline void mark_nonzero(std::uint8_t* __restrict flag, const float* __restrict v, int n) {
    for (int x = 0; x < n; ++x)
        flag[x] |= v[x] == 0.0f ? 0 : 1;
}
/// noise_model::variance at each level, times the layout's noise scale (1 where not finite).
inline void variance_row(float* __restrict var, const float* __restrict level,
                         const float* __restrict scale, int n, float shot_gain, float floor_e2) {
    using B = xsimd::batch<float>;
    constexpr int lanes = static_cast<int>(B::size);
    constexpr float big = std::numeric_limits<float>::max();
    auto one = [&](float l, float c) {
        return (std::fabs(c) <= big ? c : 1.0f) * (shot_gain * (l < 0.0f ? 0.0f : l) + floor_e2);
    };
    const B gain(shot_gain), floor(floor_e2), zero(0.0f), unit(1.0f), largest(big);
    int x = 0;
    for (; x + lanes <= n; x += lanes) {
        const B l = B::load_unaligned(level + x);
        const B c = scale ? B::load_unaligned(scale + x) : unit;
        const B base = gain * xsimd::select(l < zero, zero, l) + floor;
        (xsimd::select(xsimd::abs(c) <= largest, c, unit) * base).store_unaligned(var + x);
    }
    for (; x < n; ++x)
        var[x] = one(level[x], scale ? scale[x] : 1.0f);
}
/// The largest float not above v: |x| > v holds for a float x exactly when |x| > it.
inline float float_at_or_below(double v) {
    float f = static_cast<float>(v);
    if (static_cast<double>(f) > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
    return f;
}

/// What the closed forms read (reconstruct's state after demultiplexing and the noise model).
struct closed_form_inputs {
    const capture_meta& meta;
    const frequency_plan& plan;
    estimator_kind estimator; ///< ratio, quadrature or linear
    const plan_roles& roles;
    const std::vector<detail::subframe_image>& values;
    const std::vector<detail::subframe_image>& sums;
    const std::vector<detail::subframe_image>& saturation;
    const std::vector<float>& level; ///< the estimated noise model's signal level, or empty
    const reconstruct_options& options;
    bool have_intensity;
    bool have_noise;
    double gain;        ///< the nominal fundamentals g_1 c_1
    double t_mid_phase; ///< the homodyne midpoint [s]
    double t_ref;       ///< [s]
    int threads;
};

/// One row of the ratio or quadrature estimate after the kernel: the inputs of every
/// pixel, the kernel's maps (written in place) and the sigma maps.
struct closed_form_row {
    int width;
    const float *h0, *h90, *m0, *m90;         ///< h90: quadrature only
    const float *v_h0, *v_m0, *v_m90, *v_h90; ///< variances [electrons^2]; null without noise
    const std::uint8_t *no_data, *saturated, *kernel_why;
    float *velocity, *depth, *amplitude, *velocity_sigma, *depth_sigma;
    pixel_reason* reason;
};

/// The constants of every row.
struct closed_form_row_constants {
    bool quad;
    int noise; ///< 0: none (sigma NaN), 1: exact (sigma 0), 2: variances given
    float min_snr2, max_speed, beat, mid, per_unit;
    double gain;
};

/// One batch of finish_closed_form_row: the float inputs at in[k] + x, the outputs at
/// out[k] + x; `first` the reason from the flags alone, `kernel` the kernel's (0: none).
template <class B, bool Quad, int Noise>
inline void finish_closed_form_batch(const float* const* in, float* const* out, std::size_t x,
                                     const closed_form_row_constants& c) {
    using xsimd::select;
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    constexpr float inf = std::numeric_limits<float>::infinity();
    const B big(std::numeric_limits<float>::max()), zero(0.0f), one(1.0f);
    auto at = [&](int k) { return B::load_unaligned(in[k] + x); };
    const B h0 = at(0), h90 = Quad ? at(1) : zero, m0 = at(2), m90 = at(3);
    const B s_h0 = at(4), s_h90 = Quad ? at(5) : zero, s_m0 = at(6), s_m90 = at(7);
    const B first = at(8), kernel = at(9), v = at(10);
    const auto variance_bad = (xsimd::abs(s_h0) > big) | (xsimd::abs(s_m0) > big) |
                              (xsimd::abs(s_m90) > big) | (xsimd::abs(s_h90) > big) |
                              (s_h0 != s_h0) | (s_m0 != s_m0) | (s_m90 != s_m90) | (s_h90 != s_h90);
    const B mm = m0 * m0 + m90 * m90;
    // the estimator's denominator (|M|, or |m0| for the ratio), squared, against min_snr
    // sigmas of its noise
    const B den2 = Quad ? mm : m0 * m0;
    const B den_var = Quad ? B(0.5f) * (s_m0 + s_m90) : s_m0;
    auto low = den2 == zero;
    if constexpr (Noise == 2) low = low | (den2 < B(c.min_snr2) * den_var);
    const B av = xsimd::abs(v);
    const auto beyond = ~(av <= big) | (av > B(c.max_speed));
    // first cause that applies: the flags, the variances, the signal, the kernel, the speed
    const B code =
        select(first != zero, first,
               select(variance_bad, B(float(pixel_reason::no_data)),
                      select(low, B(float(pixel_reason::low_signal)),
                             select(kernel != zero, kernel,
                                    select(beyond, B(float(pixel_reason::out_of_range)), zero)))));
    const auto valid = code == zero;
    const B not_a_number(nan);
    code.store_unaligned(out[5] + x);
    xsimd::select(valid, v, not_a_number).store_unaligned(out[0] + x);
    xsimd::select(valid, B::load_unaligned(out[1] + x), not_a_number).store_unaligned(out[1] + x);
    {
        // the amplitude in the model's units (the gain is 1 unless the waveforms have harmonics)
        const B a = B::load_unaligned(out[2] + x);
        const B scaled = c.gain == 1.0 ? a : a / B(static_cast<float>(c.gain));
        xsimd::select(valid, scaled, not_a_number).store_unaligned(out[2] + x);
    }
    if constexpr (Noise != 2) {
        const B fixed(Noise == 1 ? 0.0f : nan);
        xsimd::select(valid, fixed, not_a_number).store_unaligned(out[3] + x);
        xsimd::select(valid, fixed, not_a_number).store_unaligned(out[4] + x);
    } else {
        // dw = dw_dr sum_k c_k dm_k, dphi = sum_k (b_k + mid dw_dr c_k) dm_k over the
        // measurements h0, h90, m0, m90 (quadrature_sigma, ratio_sigma)
        const B safe_mm = select(mm > zero, mm, one);
        const B inv_mm = one / safe_mm;
        const B inv_m0 = Quad ? inv_mm : one / select(m0 != zero, m0, one);
        const B ratio = Quad ? (h0 * m0 + h90 * m90) * inv_mm : h0 * inv_m0;
        const B one_minus = one - ratio;
        const B q = select(one_minus != zero, one_minus, one);
        const B dw_dr = B(-c.beat) / (q * q);
        const B c_h0 = Quad ? m0 * inv_mm : inv_m0;
        const B c_h90 = Quad ? m90 * inv_mm : zero;
        const B c_m0 = Quad ? (h0 - B(2.0f) * ratio * m0) * inv_mm : -ratio * inv_m0;
        const B c_m90 = Quad ? (h90 - B(2.0f) * ratio * m90) * inv_mm : zero;
        const B b_m0 = m90 * inv_mm, b_m90 = -m0 * inv_mm;
        const B sum_c =
            c_h0 * c_h0 * s_h0 + c_h90 * c_h90 * s_h90 + c_m0 * c_m0 * s_m0 + c_m90 * c_m90 * s_m90;
        const B k = B(c.mid) * dw_dr;
        const B p_h0 = k * c_h0, p_h90 = k * c_h90, p_m0 = b_m0 + k * c_m0,
                p_m90 = b_m90 + k * c_m90;
        const B var_phi =
            p_h0 * p_h0 * s_h0 + p_h90 * p_h90 * s_h90 + p_m0 * p_m0 * s_m0 + p_m90 * p_m90 * s_m90;
        const auto determined = ratio < one;
        const B per_unit(c.per_unit), infinite(inf);
        const B sv = select(determined & (sum_c == sum_c),
                            xsimd::abs(dw_dr) * xsimd::sqrt(sum_c) * per_unit, infinite);
        const B sd =
            select(determined & (var_phi == var_phi), xsimd::sqrt(var_phi) * per_unit, infinite);
        xsimd::select(valid, sv, not_a_number).store_unaligned(out[3] + x);
        xsimd::select(valid, sd, not_a_number).store_unaligned(out[4] + x);
    }
}

/// Scratch rows of finish_closed_form_row, one set per thread's band.
struct closed_form_scratch {
    std::vector<float> first, kernel, code;
};

/// The reason of every pixel of a row (first cause that applies: no_data, saturated,
/// low_signal, the kernel's mask, out_of_range), the amplitude in the model's units, the
/// sigmas of quadrature_sigma / ratio_sigma (uncertainty.hpp) at every valid pixel, NaN
/// in every map elsewhere.
template <bool Quad, int Noise>
inline void finish_closed_form_row(const closed_form_row& r, const closed_form_row_constants& c,
                                   closed_form_scratch& scratch) {
    using B = xsimd::batch<float>;
    constexpr std::size_t lanes = B::size;
    const auto n = static_cast<std::size_t>(r.width);
    scratch.first.resize(n);
    scratch.kernel.resize(n);
    scratch.code.resize(n);
    {
        const std::uint8_t* __restrict nd = r.no_data;
        const std::uint8_t* __restrict sat = r.saturated;
        const std::uint8_t* __restrict why = r.kernel_why;
        float* __restrict first = scratch.first.data();
        float* __restrict kernel = scratch.kernel.data();
        // the first cause that applies (kernels::pixel_reason_of_mask for the kernel's
        // mask), in arithmetic on 0/1 so that the loop has no branches
        constexpr int no_data = int(pixel_reason::no_data),
                      saturated = int(pixel_reason::saturated),
                      low_signal = int(pixel_reason::low_signal),
                      out_of_range = int(pixel_reason::out_of_range);
        for (std::size_t x = 0; x < n; ++x) {
            const int w = why[x];
            const int d = nd[x] != 0, f = sat[x] != 0;
            const int not_finite = (w & kernels::reason::not_finite) != 0;
            const int flagged = (w & kernels::reason::saturated) != 0;
            const int weak =
                (w & (kernels::reason::zero_signal | kernels::reason::low_amplitude)) != 0;
            const int other = weak * low_signal + (1 - weak) * out_of_range;
            const int k = not_finite * no_data +
                          (1 - not_finite) * (flagged * saturated + (1 - flagged) * other);
            first[x] = static_cast<float>(d * no_data + (1 - d) * f * saturated);
            kernel[x] = static_cast<float>((w != 0) * k);
        }
    }
    // without noise the variances are read from a row of values (finite, and unused)
    const bool noisy = Noise == 2;
    const float* in[11] = {r.h0,
                           Quad ? r.h90 : r.h0,
                           r.m0,
                           r.m90,
                           noisy ? r.v_h0 : r.h0,
                           noisy && Quad ? r.v_h90 : r.h0,
                           noisy ? r.v_m0 : r.h0,
                           noisy ? r.v_m90 : r.h0,
                           scratch.first.data(),
                           scratch.kernel.data(),
                           r.velocity};
    float* out[6] = {r.velocity,       r.depth,       r.amplitude,
                     r.velocity_sigma, r.depth_sigma, scratch.code.data()};
    std::size_t x = 0;
    for (; x + lanes <= n; x += lanes)
        finish_closed_form_batch<B, Quad, Noise>(in, out, x, c);
    if (x < n) {
        // the last pixels through one padded batch
        const std::size_t left = n - x;
        alignas(64) float tail_in[11][lanes], tail_out[6][lanes];
        const float* tin[11];
        float* tout[6];
        for (int k = 0; k < 11; ++k) {
            for (std::size_t i = 0; i < lanes; ++i)
                tail_in[k][i] = i < left ? in[k][x + i] : 1.0f;
            tin[k] = tail_in[k];
        }
        for (int k = 0; k < 6; ++k) {
            for (std::size_t i = 0; i < lanes; ++i)
                tail_out[k][i] = i < left && k < 5 ? out[k][x + i] : 1.0f;
            tout[k] = tail_out[k];
        }
        finish_closed_form_batch<B, Quad, Noise>(tin, tout, 0, c);
        for (int k = 0; k < 6; ++k)
            for (std::size_t i = 0; i < left; ++i)
                out[k][x + i] = tail_out[k][i];
    }
    const float* __restrict code = scratch.code.data();
    auto* __restrict reason = r.reason;
    for (std::size_t i = 0; i < n; ++i)
        reason[i] = static_cast<pixel_reason>(static_cast<std::uint8_t>(code[i]));
}

/// The closed forms (ratio, quadrature, the paper's linear formula) at every pixel: per band
/// of rows, the SIMD kernel (not for the linear formula), then each pixel's reason, its maps
/// and sigmas; invalid pixels get NaN maps. With `count`, also out.counts. Bands are shared
/// out to the threads; every pixel's result is the same for any thread count.
inline void closed_form_rows(const closed_form_inputs& in, reconstruction& out, bool count) {
    const capture_meta& meta = in.meta;
    const int W = meta.width, H = meta.height;
    const bool quad = in.estimator == estimator_kind::quadrature;
    const bool linear = in.estimator == estimator_kind::linear;
    // the measurements used, in the order h0, m0, m90 (, h90)
    const std::array<int, 4> role{in.roles.h0, in.roles.m0, in.roles.m90, in.roles.h90};
    const int nk = quad ? 4 : 3;
    const noise_model& noise = out.noise;
    const bool from_intensity = noise.source == noise_source::intensity;
    const bool exact = noise.source == noise_source::exact;
    const bool have_noise = in.have_noise;
    const double min_snr = in.options.min_snr, max_speed = in.options.max_speed_mps;
    const double gain = in.gain;
    const frequency_plan& plan = in.plan;
    const double mid = in.t_mid_phase - in.t_ref;
    const double per_unit = 1.0 / plan.doppler_shift_per_mps(); // as propagate_closed_form
    const auto pc = kernels::plan_constants::of(plan);
    kernels::pixel_options po;
    po.max_speed_mps = static_cast<float>(in.options.max_speed_mps);
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    const closed_form_row_constants row_constants{quad,
                                                  have_noise ? 2 : (exact ? 1 : 0),
                                                  static_cast<float>(min_snr * min_snr),
                                                  float_at_or_below(max_speed),
                                                  static_cast<float>(plan.beat_rad_s()),
                                                  static_cast<float>(mid),
                                                  static_cast<float>(per_unit),
                                                  gain};
    // bands big enough to amortise a kernel call, and several per thread
    int rows = std::clamp(16384 / std::max(W, 1), 1, 64);
    rows = std::min(rows, std::max(1, (H + 4 * in.threads - 1) / (4 * in.threads)));
    const int bands = H > 0 ? (H + rows - 1) / rows : 0;
    std::array<std::atomic<std::size_t>, pixel_reason_count> counts{};
    detail::parallel_rows(bands, in.threads, in.options.progress, [&](int band) {
        const int y0 = band * rows, n = std::min(H, y0 + rows) - y0;
        const std::size_t band_pixels = static_cast<std::size_t>(n) * static_cast<std::size_t>(W);
        std::vector<std::uint8_t> why;
        if (!linear) {
            why.resize(band_pixels);
            auto plane = [&](int j) {
                const auto v = in.values[static_cast<std::size_t>(j)].value.view();
                return image_view<const float>(v.row(y0), W, n, v.row_stride);
            };
            auto map = [&](image_buffer<float>& m) {
                return image_view<float>(m.row(y0), W, n, m.row_stride);
            };
            // the phase is not kept: a null view is not written
            const kernels::corrected_maps maps{map(out.velocity_mps), image_view<float>{},
                                               map(out.depth_m), map(out.amplitude),
                                               image_view<std::uint8_t>(why.data(), W, n)};
#if defined(DTOF_HAVE_KERNELS_DISPATCH)
            if (quad)
                kernels::dispatched::corrected_depth(
                    pc,
                    kernels::quadrature_planes<float>{plane(in.roles.h0), plane(in.roles.h90),
                                                      plane(in.roles.m0), plane(in.roles.m90)},
                    maps, mid, po);
            else
                kernels::dispatched::corrected_depth(
                    pc,
                    kernels::ratio_depth_planes<float>{plane(in.roles.h0), plane(in.roles.m0),
                                                       plane(in.roles.m90)},
                    maps, mid, po);
#else
            if (quad)
                kernels::corrected_depth(
                    xsimd::default_arch{}, pc,
                    kernels::quadrature_planes<float>{plane(in.roles.h0), plane(in.roles.h90),
                                                      plane(in.roles.m0), plane(in.roles.m90)},
                    maps, mid, po);
            else
                kernels::corrected_depth(xsimd::default_arch{}, pc,
                                         kernels::ratio_depth_planes<float>{plane(in.roles.h0),
                                                                            plane(in.roles.m0),
                                                                            plane(in.roles.m90)},
                                         maps, mid, po);
#endif
        }
        std::array<std::size_t, pixel_reason_count> local{};
        // per row: the reasons found from the flags alone, and each measurement's variance
        std::vector<std::uint8_t> no_data(static_cast<std::size_t>(W)), saturated(no_data);
        std::vector<float> variances(have_noise ? 4 * static_cast<std::size_t>(W) : 0);
        closed_form_scratch scratch;
        for (int y = y0; y < y0 + n; ++y) {
            const float* value[4] = {};
            const float* variance[4] = {};
            const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(W);
            std::uint8_t* nd = no_data.data();
            std::uint8_t* sat = saturated.data();
            std::fill(no_data.begin(), no_data.end(), std::uint8_t{0});
            std::fill(saturated.begin(), saturated.end(), std::uint8_t{0});
            for (int k = 0; k < nk; ++k) {
                const auto u = static_cast<std::size_t>(role[static_cast<std::size_t>(k)]);
                const auto& v = in.values[u];
                value[k] = v.value.view().row(y);
                // a sample, or its A + B, not finite there
                mark_zero(nd, v.valid.row(y), W);
                if (in.have_intensity) mark_zero(nd, in.sums[u].valid.row(y), W);
                const auto& f = in.saturation[u];
                if (!f.empty())
                    mark_nonzero(sat, f.value.view().row(y), W);
                else if (!f.flags.empty())
                    mark_nonzero(sat, f.flags.row(y), W);
                // the variance of the value [electrons^2]: the noise model at the pixel's
                // A + B (or signal level), times the layout's noise scale
                if (have_noise) {
                    float* var = variances.data() + static_cast<std::size_t>(k) * W;
                    variance_row(
                        var,
                        from_intensity ? in.sums[u].value.view().row(y) : in.level.data() + row,
                        v.scale.empty() ? nullptr : v.scale.row(y), W,
                        static_cast<float>(noise.shot_gain), static_cast<float>(noise.floor_e2));
                    variance[k] = var;
                }
            }
            const std::size_t band_row = static_cast<std::size_t>(y - y0) * W;
            if (!linear) {
                const closed_form_row r{W,
                                        value[0],
                                        quad ? value[3] : nullptr,
                                        value[1],
                                        value[2],
                                        variance[0],
                                        variance[1],
                                        variance[2],
                                        variance[3],
                                        nd,
                                        sat,
                                        why.data() + band_row,
                                        out.velocity_mps.row(y),
                                        out.depth_m.row(y),
                                        out.amplitude.row(y),
                                        out.velocity_sigma_mps.row(y),
                                        out.depth_sigma_m.row(y),
                                        out.reason.row(y)};
                const int nz = row_constants.noise;
                if (quad)
                    nz == 2   ? finish_closed_form_row<true, 2>(r, row_constants, scratch)
                    : nz == 1 ? finish_closed_form_row<true, 1>(r, row_constants, scratch)
                              : finish_closed_form_row<true, 0>(r, row_constants, scratch);
                else
                    nz == 2   ? finish_closed_form_row<false, 2>(r, row_constants, scratch)
                    : nz == 1 ? finish_closed_form_row<false, 1>(r, row_constants, scratch)
                              : finish_closed_form_row<false, 0>(r, row_constants, scratch);
                if (count) {
                    const pixel_reason* reason = out.reason.row(y);
                    for (int x = 0; x < W; ++x)
                        ++local[static_cast<std::size_t>(reason[x])];
                }
                continue;
            }
            // the paper's linear formula, pixel by pixel in double
            auto solve = [&](int x) {
                if (nd[x]) return pixel_reason::no_data;
                if (sat[x]) return pixel_reason::saturated;
                double m[4] = {}, var[4] = {};
                for (int k = 0; k < nk; ++k) {
                    m[k] = value[k][x];
                    if (have_noise) {
                        var[k] = variance[k][x];
                        if (!std::isfinite(var[k])) return pixel_reason::no_data;
                    }
                }
                const double h0 = m[0], m0 = m[1], m90 = m[2];
                const double denominator = std::fabs(m0);
                const double denominator_var = var[1];
                if (denominator == 0.0 ||
                    (have_noise && denominator < min_snr * std::sqrt(denominator_var)))
                    return pixel_reason::low_signal;
                const std::size_t i = row + static_cast<std::size_t>(x);
                const double r = h0 / m0;
                const double dw = -r * plan.beat_rad_s();
                const double v = plan.velocity_of_shift(dw);
                const auto ph = homodyne_phase(m0, m90);
                const double depth =
                    corrected_depth(plan, ph.phase_rad, dw, in.t_mid_phase, in.t_ref);
                const double amp = amplitude_of_magnitude(plan, ph.magnitude, dw) / gain;
                if (!std::isfinite(v) || std::fabs(v) > max_speed)
                    return pixel_reason::out_of_range;
                out.velocity_mps.pixels[i] = static_cast<float>(v);
                out.depth_m.pixels[i] = static_cast<float>(depth);
                out.amplitude.pixels[i] = static_cast<float>(amp);
                if (have_noise) {
                    const estimate_sigma s = ratio_sigma(
                        plan, h0, m0, m90,
                        {std::sqrt(var[0]), std::sqrt(var[1]), std::sqrt(var[2])}, mid, true);
                    out.velocity_sigma_mps.pixels[i] = static_cast<float>(s.velocity_mps);
                    out.depth_sigma_m.pixels[i] = static_cast<float>(s.depth_m);
                } else if (exact) {
                    out.velocity_sigma_mps.pixels[i] = out.depth_sigma_m.pixels[i] = 0.0f;
                }
                return pixel_reason::ok;
            };
            for (int x = 0; x < W; ++x) {
                const pixel_reason r = solve(x);
                const std::size_t i = row + static_cast<std::size_t>(x);
                out.reason.pixels[i] = r;
                ++local[static_cast<std::size_t>(r)];
                if (r != pixel_reason::ok)
                    out.velocity_mps.pixels[i] = out.depth_m.pixels[i] = out.amplitude.pixels[i] =
                        out.velocity_sigma_mps.pixels[i] = out.depth_sigma_m.pixels[i] = nan;
            }
        }
        if (count)
            for (std::size_t r = 0; r < local.size(); ++r)
                counts[r] += local[r];
    });
    if (count)
        for (std::size_t r = 0; r < counts.size(); ++r)
            out.counts[r] = counts[r];
}

} // namespace pipeline_detail

} // inline namespace
} // namespace dtof
