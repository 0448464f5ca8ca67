#pragma once
// Denoising by pooling the raw measurements of similar pixels (docs/denoising.md).
//
// A velocity map is a ratio of two noisy measurements per pixel, heavy-tailed
// where the denominator is weak; averaging velocities therefore weights the
// pixels wrongly and lets outliers through. Pooling the measurements before
// the ratio does not: every pixel j of a set that shares one velocity has
// H_j = r M_j (H = h_0 - i h_90, M = m_0 - i m_90 for the quadrature
// estimator, h = r m for the ratio estimator), and the maximum-likelihood
// shared ratio over weights w_j is the least-squares slope
//     r = sum_j w_j Re(H_j conj M_j) / sum_j w_j |M_j|^2,
// w_j = s_j / var(H_j), s_j the similarity of pixel j to the pixel being
// estimated. The slope is inverted exactly as the per-pixel estimators invert
// their ratio (quadrature_velocity, velocity_of_ratio). Depth pools the
// homodyne phasors the same way, arg sum_j s_j |M_j| M_j / var(M_j) (the
// maximum-likelihood phase of phasors of known magnitude), then the
// velocity correction of the per-pixel estimator.
//
// The sigmas describe the pooled values: the delta method through the
// weighted sums, the similarities taken as fixed, every measurement of every
// pooled pixel an independent error. When the measurements were resampled (a
// second sensor, an alignment warp) the neighbours' errors are correlated;
// the variances to pass are then those of the samples before resampling (the
// noise model without the layout's noise scale), since a sum over a window of
// resampled values weights each original sample by about its own weight.
//
// The similarity pool_measurements uses is any function of the two pixels;
// pooled_denoise's comes from what the camera gives: the raw homodyne phase
// (depth) and magnitude (amplitude) of the two pixels, a joint bilateral
// kernel. The phase difference is scaled by its own predicted noise (the
// same surface gives a standard normal), the log magnitude by a fixed width
// (albedo texture changes the amplitude within one surface; only large
// changes tell surfaces apart). Pixels that are not usable are not pooled and
// come out NaN. Each pixel is a fixed sum in a fixed order: the result is the
// same for any thread count.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "../align/row_loop.hpp"
#include "../core/constants.hpp"
#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../core/plan.hpp"
#include "../core/view.hpp"
#include "../estimate/phase.hpp"
#include "../estimate/quadrature.hpp"
#include "../estimate/ratio.hpp"

namespace dtof {

/// Which closed form the pooled ratio is inverted with.
enum class pooled_estimator { quadrature, ratio };

/// The raw measurements of every pixel [electrons] and their variances
/// [electrons^2], all of one size. h90 and var_h90 are read by the
/// quadrature estimator only. A pixel is pooled only where `usable` is
/// nonzero, and estimated only where `estimate` is (empty: where usable).
///
/// Which pixels to pool must not depend on the noise of H: leaving out the
/// pixels whose own ratio fell out of range, say, keeps the noise draws that
/// pull r towards zero and biases the pool (at ~1e5 electrons, where the
/// per-pixel sigma is near the range, it shrinks the velocity to a third).
/// Such pixels are pooled and not estimated.
struct pooled_measurements {
    image_view<const float> h0, h90, m0, m90;
    image_view<const float> var_h0, var_h90, var_m0, var_m90;
    image_view<const std::uint8_t> usable;
    image_view<const std::uint8_t> estimate{};
};

struct pooled_options {
    int search_radius = 4; ///< the window is (2 r + 1)^2 pixels
    /// Width of the depth kernel in sigmas of the phase difference of two pixels.
    double depth_strength = 3.0;
    /// Width of the amplitude kernel on ln |M_p| - ln |M_q|; 0: no amplitude term.
    double amplitude_scale = 1.0;
};

/// Pooled maps (NaN where not usable) and their 1-sigma; `pixels` is the
/// effective number of pooled pixels, (sum s)^2 / sum s^2.
struct pooled_maps {
    image_buffer<float> velocity, depth, velocity_sigma, depth_sigma, pixels;
};

namespace detail {

/// Throws domain_error unless the maps have one size and the radius is >= 0.
inline void check_pooled(const pooled_measurements& m, bool quad, int search_radius) {
    const int w = m.m0.width, h = m.m0.height;
    if (search_radius < 0)
        throw domain_error("pooled denoising: the search radius must be >= 0, got " +
                           std::to_string(search_radius));
    auto check = [&](const auto& v, const char* name) {
        if (v.width != w || v.height != h)
            throw domain_error(std::string("pooled denoising: ") + name + " is " +
                               std::to_string(v.width) + " x " + std::to_string(v.height) +
                               ", m0 " + std::to_string(w) + " x " + std::to_string(h));
    };
    check(m.h0, "h0");
    check(m.m90, "m90");
    check(m.var_h0, "var_h0");
    check(m.var_m0, "var_m0");
    check(m.var_m90, "var_m90");
    check(m.usable, "usable");
    if (!m.estimate.empty()) check(m.estimate, "estimate");
    if (quad) {
        check(m.h90, "h90");
        check(m.var_h90, "var_h90");
    }
}

} // namespace detail

/// The pooled estimate of every usable pixel over the usable pixels q of its
/// window with similarity(px, py, qx, qy) > 0 (a value in [0, 1]; 1 for the
/// pixel itself). `mid` = t_mid - t_ref of the homodyne exposures, as for
/// corrected_depth. `threads` share out the rows.
template <class Similarity>
pooled_maps pool_measurements(const frequency_plan& plan, pooled_estimator kind,
                              const pooled_measurements& m, double mid, int search_radius,
                              Similarity&& similarity, int threads = 1) {
    const int w = m.m0.width, h = m.m0.height;
    const bool quad = kind == pooled_estimator::quadrature;
    detail::check_pooled(m, quad, search_radius);
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    pooled_maps out;
    out.velocity = image_buffer<float>(w, h, nan);
    out.depth = image_buffer<float>(w, h, nan);
    out.velocity_sigma = image_buffer<float>(w, h, nan);
    out.depth_sigma = image_buffer<float>(w, h, nan);
    out.pixels = image_buffer<float>(w, h, nan);
    const int R = search_radius, side = 2 * R + 1;
    const double beat = plan.beat_rad_s();
    const double per_mps = plan.doppler_shift_per_mps();
    const double metres_per_rad = speed_of_light / (2.0 * plan.illumination_rad_s());
    detail::parallel_rows(h, threads, {}, [&](int y) {
        struct member {
            int x, y;
            double w, c; ///< slope weight s / var(H), phasor weight s |M| / var(M)
        };
        std::vector<member> set;
        set.reserve(static_cast<std::size_t>(side) * static_cast<std::size_t>(side));
        for (int x = 0; x < w; ++x) {
            if (!m.usable(x, y) || (!m.estimate.empty() && !m.estimate(x, y))) continue;
            set.clear();
            double N = 0, D = 0, Pr = 0, Pm = 0, S = 0, S2 = 0; // Pm: sum c m90
            for (int qy = std::max(0, y - R); qy <= std::min(h - 1, y + R); ++qy)
                for (int qx = std::max(0, x - R); qx <= std::min(w - 1, x + R); ++qx) {
                    if (!m.usable(qx, qy)) continue;
                    const double s = (qx == x && qy == y) ? 1.0 : similarity(x, y, qx, qy);
                    if (!(s > 0)) continue;
                    const double h0 = m.h0(qx, qy), m0 = m.m0(qx, qy), m90 = m.m90(qx, qy);
                    const double h90 = quad ? m.h90(qx, qy) : 0.0;
                    if (!std::isfinite(h0 + m0 + m90 + h90)) continue;
                    const double vh =
                        quad ? m.var_h0(qx, qy) + m.var_h90(qx, qy) : m.var_h0(qx, qy);
                    const double vm = m.var_m0(qx, qy) + m.var_m90(qx, qy);
                    if (!(vh > 0) || !(vm > 0)) continue;
                    const member e{qx, qy, s / vh, s * std::hypot(m0, m90) / vm};
                    N += e.w * (quad ? h0 * m0 + h90 * m90 : h0 * m0);
                    D += e.w * (quad ? m0 * m0 + m90 * m90 : m0 * m0);
                    Pr += e.c * m0;
                    Pm += e.c * m90;
                    S += s;
                    S2 += s * s;
                    set.push_back(e);
                }
            if (!(D > 0) || set.empty()) continue;
            const double r = N / D;
            double velocity = 0, dw = 0;
            if (quad) {
                // the pooled phasors H = r M, M = sum c M_q: the per-pixel inversion of r
                // at the pooled phase
                velocity = quadrature_velocity(plan, r * Pr, r * Pm, Pr, Pm);
                dw = velocity * per_mps;
            } else {
                dw = exact_doppler_shift_of_ratio(plan, r);
                velocity = plan.velocity_of_shift(dw);
            }
            const double P2 = Pr * Pr + Pm * Pm;
            if (!std::isfinite(velocity) || !(P2 > 0)) continue;
            const double phase = std::atan2(-Pm, Pr);
            // the delta method: r, then the phase at t_ref = phase + mid dw(r)
            const double dw_dr = -beat / ((1.0 - r) * (1.0 - r));
            const double k = mid * dw_dr;
            double var_r = 0, var_psi = 0;
            for (const member& e : set) {
                const double h0 = m.h0(e.x, e.y), m0 = m.m0(e.x, e.y), m90 = m.m90(e.x, e.y);
                const double vh0 = m.var_h0(e.x, e.y), vm0 = m.var_m0(e.x, e.y),
                             vm90 = m.var_m90(e.x, e.y);
                // dr / d(measurement) and dphase / d(measurement) of this pixel
                const double r_h0 = e.w * m0 / D;
                const double r_m0 = e.w * (h0 - 2.0 * r * m0) / D;
                const double p_m0 = e.c * Pm / P2, p_m90 = -e.c * Pr / P2;
                double r_h90 = 0, r_m90 = 0, vh90 = 0;
                if (quad) {
                    const double h90 = m.h90(e.x, e.y);
                    vh90 = m.var_h90(e.x, e.y);
                    r_h90 = e.w * m90 / D;
                    r_m90 = e.w * (h90 - 2.0 * r * m90) / D;
                }
                var_r += r_h0 * r_h0 * vh0 + r_h90 * r_h90 * vh90 + r_m0 * r_m0 * vm0 +
                         r_m90 * r_m90 * vm90;
                const double a0 = p_m0 + k * r_m0, a90 = p_m90 + k * r_m90;
                var_psi += k * k * (r_h0 * r_h0 * vh0 + r_h90 * r_h90 * vh90) + a0 * a0 * vm0 +
                           a90 * a90 * vm90;
            }
            const bool determined = r < 1.0;
            out.velocity(x, y) = static_cast<float>(velocity);
            out.depth(x, y) =
                static_cast<float>(depth_of_phase(plan, wrap_phase(phase + dw * mid)));
            out.velocity_sigma(x, y) =
                determined ? static_cast<float>(std::fabs(dw_dr) * std::sqrt(var_r) / per_mps)
                           : std::numeric_limits<float>::infinity();
            out.depth_sigma(x, y) = determined
                                        ? static_cast<float>(std::sqrt(var_psi) * metres_per_rad)
                                        : std::numeric_limits<float>::infinity();
            out.pixels(x, y) = static_cast<float>(S * S / S2);
        }
    });
    return out;
}

/// The similarity pooled_denoise uses: a joint bilateral kernel on the raw
/// homodyne phase and magnitude of the two pixels (see the header comment).
class phasor_similarity {
  public:
    phasor_similarity(const pooled_measurements& m, const pooled_options& o)
        : w_(m.m0.width), amplitude_(o.amplitude_scale > 0) {
        if (!(o.depth_strength > 0))
            throw domain_error("pooled_denoise: depth_strength must be > 0, got " +
                               std::to_string(o.depth_strength));
        if (!(o.amplitude_scale >= 0))
            throw domain_error("pooled_denoise: amplitude_scale must be >= 0, got " +
                               std::to_string(o.amplitude_scale));
        depth_norm_ = static_cast<float>(1.0 / (2.0 * o.depth_strength * o.depth_strength));
        amplitude_norm_ =
            amplitude_ ? static_cast<float>(1.0 / (2.0 * o.amplitude_scale * o.amplitude_scale))
                       : 0.0f;
        const std::size_t n = m.m0.pixel_count();
        c_.assign(n, 0.0f);
        s_.assign(n, 0.0f);
        v_.assign(n, 0.0f);
        log_.assign(n, 0.0f);
        for (int y = 0; y < m.m0.height; ++y)
            for (int x = 0; x < w_; ++x) {
                const double m0 = m.m0(x, y), m90 = m.m90(x, y);
                const double a = std::hypot(m0, m90);
                if (!m.usable(x, y) || !(a > 0) || !std::isfinite(a)) continue;
                const std::size_t i = index(x, y);
                // the unit phasor, and the variance of its phase, var(M) / 2 per component
                c_[i] = static_cast<float>(m0 / a);
                s_[i] = static_cast<float>(m90 / a);
                v_[i] = static_cast<float>(0.5 * (m.var_m0(x, y) + m.var_m90(x, y)) / (a * a));
                log_[i] = static_cast<float>(std::log(a));
            }
    }
    double operator()(int px, int py, int qx, int qy) const {
        const std::size_t p = index(px, py), q = index(qx, qy);
        // the chord between the unit phasors, 2 - 2 cos(dphi) ~ dphi^2
        const float dc = c_[p] - c_[q], ds = s_[p] - s_[q];
        const float var = v_[p] + v_[q];
        if (!(var > 0)) return 0.0;
        float e = (dc * dc + ds * ds) / var * depth_norm_;
        if (amplitude_) {
            const float dl = log_[p] - log_[q];
            e += dl * dl * amplitude_norm_;
        }
        return e < 50.0f ? std::exp(-e) : 0.0;
    }

  private:
    std::size_t index(int x, int y) const {
        return static_cast<std::size_t>(y) * static_cast<std::size_t>(w_) +
               static_cast<std::size_t>(x);
    }
    int w_;
    bool amplitude_;
    float depth_norm_ = 0, amplitude_norm_ = 0;
    std::vector<float> c_, s_, v_, log_;
};

namespace detail {

/// The per-pixel terms of pooled_denoise's sums: every sum over the window is
/// sum_q s q_k (the linear terms) or sum_q s^2 q_k (the variance terms), so
/// the terms of each pixel are computed once; padded rows as in nlm.hpp.
enum pooled_term : int {
    // the similarity's guides
    guide_c,
    guide_s,
    guide_var,
    guide_log,
    pool_mask,
    // times s: the slope's numerator and denominator, the phasor, the count
    lin_hm,
    lin_mm,
    lin_pr,
    lin_pm,
    lin_one,
    // times s^2: var(r) D^2 = q1 + q2 - 4 r q3 + 4 r^2 q4; the phase's c^2 var(m) and c w terms
    sq_1,
    sq_2,
    sq_3,
    sq_4,
    sq_c0,
    sq_c90,
    sq_x0h,
    sq_x0m,
    sq_x90h,
    sq_x90m,
    sq_one,
    pooled_terms
};

} // namespace detail

/// Pools the measurements of each usable pixel with those of its window that
/// look like the same surface (phasor_similarity) and estimates from the pools.
///
/// The same estimate as pool_measurements with a phasor_similarity, computed
/// four pixels at a time in single precision from moments: the second pass of
/// the delta method is expanded into sums of per-pixel terms times s^2, e.g.
/// sum w^2 (h - 2 r m)^2 var(m) = sum w^2 h^2 var(m) - 4 r sum w^2 h m var(m) +
/// 4 r^2 sum w^2 m^2 var(m), so one pass over the window gives everything.
inline pooled_maps pooled_denoise(const frequency_plan& plan, pooled_estimator kind,
                                  const pooled_measurements& m, double mid,
                                  const pooled_options& options = {}, int threads = 1) {
    using namespace detail;
    const bool quad = kind == pooled_estimator::quadrature;
    detail::check_pooled(m, quad, options.search_radius);
    if (!(options.depth_strength > 0))
        throw domain_error("pooled_denoise: depth_strength must be > 0, got " +
                           std::to_string(options.depth_strength));
    if (!(options.amplitude_scale >= 0))
        throw domain_error("pooled_denoise: amplitude_scale must be >= 0, got " +
                           std::to_string(options.amplitude_scale));
    const int w = m.m0.width, h = m.m0.height, R = options.search_radius;
    const bool amplitude = options.amplitude_scale > 0;
    const float depth_norm =
        static_cast<float>(1.0 / (2.0 * options.depth_strength * options.depth_strength));
    const float amplitude_norm =
        amplitude
            ? static_cast<float>(1.0 / (2.0 * options.amplitude_scale * options.amplitude_scale))
            : 0.0f;
    const std::size_t W4 = round_up_4(static_cast<std::size_t>(w));
    const std::size_t pad = static_cast<std::size_t>(R);
    const std::size_t stride = round_up_4(W4 + 2 * pad);
    const std::size_t total = stride * static_cast<std::size_t>(h);
    std::vector<std::vector<float>> t(pooled_terms, std::vector<float>(total, 0.0f));
    std::fill(t[guide_var].begin(), t[guide_var].end(), 1.0f); // finite where unusable
    parallel_rows(h, threads, {}, [&](int y) {
        for (int x = 0; x < w; ++x) {
            if (!m.usable(x, y)) continue;
            const double h0 = m.h0(x, y), m0 = m.m0(x, y), m90 = m.m90(x, y);
            const double h90 = quad ? m.h90(x, y) : 0.0;
            const double vh0 = m.var_h0(x, y), vh90 = quad ? m.var_h90(x, y) : 0.0;
            const double vm0 = m.var_m0(x, y), vm90 = m.var_m90(x, y);
            const double vh = vh0 + vh90, vm = vm0 + vm90, a = std::hypot(m0, m90);
            if (!std::isfinite(h0 + m0 + m90 + h90 + vh + vm) || !(vh > 0) || !(vm > 0) || !(a > 0))
                continue;
            const double iv = 1.0 / vh, cm = a / vm, iv2 = iv * iv;
            // the ratio estimator: no h90, and m90 only in the phase
            const double q90 = quad ? 1.0 : 0.0;
            const double v[pooled_terms] = {
                m0 / a,
                m90 / a,
                0.5 * vm / (a * a),
                std::log(a),
                1.0,
                iv * (h0 * m0 + h90 * m90),
                iv * (m0 * m0 + q90 * m90 * m90),
                cm * m0,
                cm * m90,
                1.0,
                iv2 * (m0 * m0 * vh0 + m90 * m90 * vh90),
                iv2 * (h0 * h0 * vm0 + h90 * h90 * vm90),
                iv2 * (h0 * m0 * vm0 + h90 * m90 * vm90),
                iv2 * (m0 * m0 * vm0 + q90 * m90 * m90 * vm90),
                cm * cm * vm0,
                cm * cm * vm90,
                cm * iv * h0 * vm0,
                cm * iv * m0 * vm0,
                cm * iv * h90 * vm90,
                q90 * cm * iv * m90 * vm90,
                1.0,
            };
            const std::size_t k =
                static_cast<std::size_t>(y) * stride + pad + static_cast<std::size_t>(x);
            for (int j = 0; j < pooled_terms; ++j)
                t[static_cast<std::size_t>(j)][k] = static_cast<float>(v[j]);
        }
    });
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    pooled_maps out;
    out.velocity = image_buffer<float>(w, h, nan);
    out.depth = image_buffer<float>(w, h, nan);
    out.velocity_sigma = image_buffer<float>(w, h, nan);
    out.depth_sigma = image_buffer<float>(w, h, nan);
    out.pixels = image_buffer<float>(w, h, nan);
    const double beat = plan.beat_rad_s();
    const double per_mps = plan.doppler_shift_per_mps();
    const double metres_per_rad = speed_of_light / (2.0 * plan.illumination_rad_s());
    constexpr int first_sum = lin_hm, sums = pooled_terms - first_sum;
    const float* plane[pooled_terms];
    for (int j = 0; j < pooled_terms; ++j)
        plane[j] = t[static_cast<std::size_t>(j)].data();
    parallel_rows(h, threads, {}, [&](int y) {
        // the sums of row y, term by term, in a fixed order of offsets
        std::vector<float> acc(static_cast<std::size_t>(sums) * W4, 0.0f);
        const std::size_t row_p = static_cast<std::size_t>(y) * stride + pad;
        float* const out0 = acc.data();
        for (int dy = -R; dy <= R; ++dy) {
            const int qy = y + dy;
            if (qy < 0 || qy >= h) continue;
            for (int dx = -R; dx <= R; ++dx) {
                const std::size_t row_q = static_cast<std::size_t>(
                    static_cast<std::ptrdiff_t>(static_cast<std::size_t>(qy) * stride + pad) + dx);
                const bool centre = dx == 0 && dy == 0;
                for (std::size_t x = 0; x < W4; x += 4) {
                    const std::size_t p = row_p + x, q = row_q + x;
                    f32x4 sim = load4(plane[pool_mask] + q);
                    if (!centre) {
                        // the chord between the unit phasors, 2 - 2 cos(dphi) ~ dphi^2
                        const f32x4 dc = load4(plane[guide_c] + p) - load4(plane[guide_c] + q);
                        const f32x4 ds = load4(plane[guide_s] + p) - load4(plane[guide_s] + q);
                        f32x4 e = (dc * dc + ds * ds) /
                                  (load4(plane[guide_var] + p) + load4(plane[guide_var] + q)) *
                                  splat4(depth_norm);
                        if (amplitude) {
                            const f32x4 dl =
                                load4(plane[guide_log] + p) - load4(plane[guide_log] + q);
                            e += dl * dl * splat4(amplitude_norm);
                        }
                        sim = sim * exp_negative4(min4(e, splat4(100.0f)));
                    }
                    const f32x4 sim2 = sim * sim;
                    float* a = out0 + x;
                    for (int j = lin_hm; j <= lin_one; ++j, a += W4)
                        store4(a, load4(a) + sim * load4(plane[j] + q));
                    for (int j = sq_1; j <= sq_one; ++j, a += W4)
                        store4(a, load4(a) + sim2 * load4(plane[j] + q));
                }
            }
        }
        for (int x = 0; x < w; ++x) {
            const std::size_t k = row_p + static_cast<std::size_t>(x);
            if (!(t[pool_mask][k] > 0) || (!m.estimate.empty() && !m.estimate(x, y))) continue;
            auto sum = [&](int j) {
                return static_cast<double>(acc[static_cast<std::size_t>(j - first_sum) * W4 +
                                               static_cast<std::size_t>(x)]);
            };
            const double D = sum(lin_mm), Pr = sum(lin_pr), Pm = sum(lin_pm);
            const double P2 = Pr * Pr + Pm * Pm;
            if (!(D > 0) || !(P2 > 0)) continue;
            const double r = sum(lin_hm) / D;
            double velocity = 0, dw = 0;
            if (quad) {
                velocity = quadrature_velocity(plan, r * Pr, r * Pm, Pr, Pm);
                dw = velocity * per_mps;
            } else {
                dw = exact_doppler_shift_of_ratio(plan, r);
                velocity = plan.velocity_of_shift(dw);
            }
            if (!std::isfinite(velocity)) continue;
            const double phase = std::atan2(-Pm, Pr);
            const double dw_dr = -beat / ((1.0 - r) * (1.0 - r));
            const double k_d = mid * dw_dr / D; // d(phase at t_ref) / d(r D)
            // sum w^2 (dr D / dm)^2 var(m) over m0 and m90, and sum w^2 (dr D / dh)^2 var(h)
            const double g =
                std::max(sum(sq_2) - 4.0 * r * sum(sq_3) + 4.0 * r * r * sum(sq_4), 0.0);
            const double var_r = (sum(sq_1) + g) / (D * D);
            const double var_psi =
                std::max(k_d * k_d * (sum(sq_1) + g) +
                             (Pm * Pm * sum(sq_c0) + Pr * Pr * sum(sq_c90)) / (P2 * P2) +
                             2.0 * k_d / P2 *
                                 (Pm * (sum(sq_x0h) - 2.0 * r * sum(sq_x0m)) -
                                  Pr * (sum(sq_x90h) - 2.0 * r * sum(sq_x90m))),
                         0.0);
            const bool determined = r < 1.0;
            out.velocity(x, y) = static_cast<float>(velocity);
            out.depth(x, y) =
                static_cast<float>(depth_of_phase(plan, wrap_phase(phase + dw * mid)));
            out.velocity_sigma(x, y) =
                determined ? static_cast<float>(std::fabs(dw_dr) * std::sqrt(var_r) / per_mps)
                           : std::numeric_limits<float>::infinity();
            out.depth_sigma(x, y) = determined
                                        ? static_cast<float>(std::sqrt(var_psi) * metres_per_rad)
                                        : std::numeric_limits<float>::infinity();
            out.pixels(x, y) = static_cast<float>(sum(lin_one) * sum(lin_one) / sum(sq_one));
        }
    });
    return out;
}

} // namespace dtof
