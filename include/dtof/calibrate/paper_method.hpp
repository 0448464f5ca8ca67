#pragma once
// The paper's calibration (Sec. 5, "Correcting for Higher-order Harmonics",
// "Calibrating Phase Response", "Verification of Calibration Procedure"),
// fitted from a sweep of a static target and applied around the closed-form
// estimators (docs/calibration.md, "The paper's method"):
//
//   1. static offsets: one table per heterodyne subframe, o(phi) = h / |M|
//      against the raw homodyne phase, shared by all pixels
//      (static_offset.hpp); subtracted from the raw heterodyne readings
//      before estimating (`apply_paper_static_offsets`);
//   2. phase response: per pixel, the true phase as a polynomial of the
//      measured one (the paper: fifth order), its zeroth-order part being
//      the pixel's fixed-pattern phase; applied to the depth after
//      estimating (`apply_paper_response`);
//   3. Doppler response: per pixel, a gain from measured to true velocity
//      (the paper: "the curve is linear"), applied to the velocity after
//      estimating.
//
// Conventions, checked against the exact forward model (tests/calibrate):
//   - a sensor phase offset phi_s on every subframe reads as the phase
//     phi + phi_s, exactly as a larger depth (harmonic n by n phi_s): the
//     true phase of pixel p at step s is 2 w_g d_p / c + phi_s (wrapped);
//   - a sensor frequency offset df on every subframe reads as the radial
//     velocity v = -c df / (2 f_g) (towards the camera positive); the
//     homodyne phase then drifts as phi + phi_s + 2 pi df t_mid.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "../core/constants.hpp"
#include "../core/view.hpp"
#include "../estimate/phase.hpp"
#include "../estimate/quadrature.hpp"
#include "../estimate/ratio.hpp"
#include "../pipeline/roles.hpp"
#include "calibration.hpp"
#include "error.hpp"
#include "fourier.hpp"
#include "periodic_table.hpp"
#include "polynomial.hpp"
#include "static_offset.hpp"

namespace dtof {

/// What `fit_paper_calibration` determined, and how well it explains the sweep.
struct paper_fit {
    paper_parameters parameters;
    /// Per pixel: the circular mean of (raw measured - true) phase over the
    /// zero-frequency-offset frames [rad]: the fixed-pattern (zeroth-order)
    /// part of the phase response, reported; the polynomial already holds it.
    /// NaN where the pixel could not be calibrated.
    image_buffer<float> fixed_pattern_rad;
    /// rms_map: per pixel RMS phase residual [rad] after correction over the
    /// zero-frequency-offset frames (not electrons). rms_e: RMS over those
    /// readings of |M| times the phase residual, the error of the homodyne
    /// phasor across its direction [electrons]. normalised_rms: the same
    /// divided by its noise sigma from the frames' variances (NaN without).
    calibration_residuals residuals;
    /// Per pixel RMS over the sweep after calibration: depth [m] against the
    /// target (every frame, midpoint phase) and velocity [m/s] against
    /// v = -c df / (2 f_g) (every frame). NaN where uncalibrated.
    image_buffer<float> depth_rms_m;
    image_buffer<float> velocity_rms_mps;
    /// One entry per sweep frame: its offsets and the RMS over the calibrated
    /// pixels with and without the calibration.
    std::vector<calibration_step> steps;
};

namespace detail {

/// The periodic table through `values` at N uniform nodes 2 pi i / N: the
/// trigonometric interpolant (order (N - 1) / 2) of the nodes, so a table of
/// a Fourier series of lower order is reproduced exactly, slopes included.
inline periodic_table paper_table_of_nodes(const std::vector<double>& values) {
    const std::size_t n = values.size();
    if (n < 4)
        throw calibration_error("paper static offset table: " + std::to_string(n) +
                                " nodes; expected at least 4");
    const std::size_t order = (n - 1) / 2;
    double mean = 0.0;
    for (double v : values)
        mean += v;
    mean /= static_cast<double>(n);
    std::vector<double> a(order, 0.0), b(order, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t k = 1; k <= order; ++k) {
            // k i mod n keeps the argument exact
            const double arg = two_pi * static_cast<double>((k * i) % n) / static_cast<double>(n);
            a[k - 1] += values[i] * std::cos(arg);
            b[k - 1] += values[i] * std::sin(arg);
        }
    }
    for (std::size_t k = 0; k < order; ++k) {
        a[k] *= 2.0 / static_cast<double>(n);
        b[k] *= 2.0 / static_cast<double>(n);
    }
    return periodic_table(fourier_series(mean, std::move(a), std::move(b)), static_cast<int>(n));
}

/// Monomial coefficients in phi of a Legendre series in x = phi / pi - 1.
inline std::vector<double> paper_monomials_of_legendre(const std::vector<double>& legendre) {
    const std::size_t terms = legendre.size();
    // p_x[j]: coefficient of x^j of sum_n c_n P_n(x)
    std::vector<double> p_x(terms, 0.0);
    std::vector<double> prev(terms, 0.0), cur(terms, 0.0), next(terms, 0.0);
    if (terms > 0) {
        prev[0] = 1.0; // P_0
        p_x[0] += legendre[0];
    }
    if (terms > 1) {
        cur[1] = 1.0; // P_1
        p_x[1] += legendre[1];
    }
    for (std::size_t k = 1; k + 1 < terms; ++k) {
        const double kd = static_cast<double>(k);
        std::fill(next.begin(), next.end(), 0.0);
        for (std::size_t j = 0; j + 1 < terms; ++j)
            next[j + 1] += (2 * kd + 1) * cur[j] / (kd + 1);
        for (std::size_t j = 0; j < terms; ++j)
            next[j] -= kd * prev[j] / (kd + 1);
        for (std::size_t j = 0; j < terms; ++j)
            p_x[j] += legendre[k + 1] * next[j];
        prev.swap(cur);
        cur.swap(next);
    }
    // x^j = (phi / pi - 1)^j = sum_i binom(j, i) (phi / pi)^i (-1)^(j - i)
    std::vector<double> out(terms, 0.0);
    for (std::size_t j = 0; j < terms; ++j) {
        double binom = 1.0;
        for (std::size_t i = 0; i <= j; ++i) {
            if (i > 0) binom = binom * static_cast<double>(j - i + 1) / static_cast<double>(i);
            const double sign = (j - i) % 2 == 0 ? 1.0 : -1.0;
            out[i] += p_x[j] * binom * sign / std::pow(pi, static_cast<double>(i));
        }
    }
    return out;
}

/// sum_i c_i phi^i (Horner, double) of pixel (x, y) of the coefficient planes.
inline double paper_polynomial_at(const plane_stack<float>& c, int x, int y, double phi) {
    const std::size_t at = static_cast<std::size_t>(y) * static_cast<std::size_t>(c.width) +
                           static_cast<std::size_t>(x);
    double v = 0.0;
    for (int i = c.planes - 1; i >= 0; --i)
        v = v * phi + static_cast<double>(c.plane(i)[at]);
    return v;
}

inline bool paper_valid(const sweep_frame& f, int j, int x, int y) {
    const auto u = static_cast<std::size_t>(j);
    return u >= f.valid.size() || f.valid[u].empty() || f.valid[u](x, y) != 0;
}

} // namespace detail

/// The paper's tables from a sweep of a static target (docs/calibration.md,
/// "The paper's method").
///
/// `sweep`: demultiplexed captures of a static target; every frame's meta as
/// programmed (offsets included) and its step's offsets against the first
/// frame. The roles (heterodyne psi = 0 and, for a quadrature plan, pi/2;
/// homodyne psi = 0 and pi/2) and the frequency plan are those of the first
/// frame with its offsets removed, and hold for every frame.
/// `target_depth_m`: the target's distance along every pixel's ray [m]; a NaN
/// or non-positive distance leaves the pixel uncalibrated.
/// `polynomial_degree`: degree D of the per-pixel phase polynomial (the paper: 5).
/// `static_offset_order`: Fourier harmonics of the static offset curves; it is
/// lowered to what the pooled raw phases support (no gap wider than pi / K,
/// 2 K + 1 readings), and the sweep is refused if that is less than 1.
/// `static_table_size`: nodes of the stored static offset tables.
///
/// Uses the zero-frequency-offset frames for the static offsets and the phase
/// polynomial, the others for the Doppler gain (least squares through the
/// origin of true against measured velocity, weighted by the homodyne
/// magnitude squared the estimator divides by). A pixel is used in a frame
/// where its heterodyne and homodyne readings are valid and finite and its
/// homodyne pair is not zero; a pixel with fewer than D + 1 such frames at
/// zero frequency offset, or none at another, stays uncalibrated (NaN planes,
/// gain and fixed pattern).
///
/// Throws calibration_error for a sweep without frames, of frames of other
/// sizes or subframe counts than the first, without the roles or plan the
/// estimators need, with fewer than max(D + 1, 3) distinct phase offsets at
/// zero frequency offset, or without a frequency offset other than zero, and
/// when no pixel can be calibrated.
inline paper_fit fit_paper_calibration(std::span<const sweep_frame> sweep,
                                       image_view<const float> target_depth_m,
                                       int polynomial_degree = 5, int static_offset_order = 8,
                                       int static_table_size = 128) {
    const std::string where = "fit_paper_calibration: ";
    if (sweep.empty()) throw calibration_error(where + "the sweep has no frames");
    if (polynomial_degree < 0)
        throw calibration_error(where + "polynomial degree " + std::to_string(polynomial_degree) +
                                " is negative");
    const sweep_frame& first = sweep.front();
    const int W = first.meta.width, H = first.meta.height;
    const std::size_t subframes = first.meta.subframes.size();
    if (W <= 0 || H <= 0)
        throw calibration_error(where + "the first frame is " + std::to_string(W) + " x " +
                                std::to_string(H) + " pixels");
    auto size_text = [](int w, int h) { return std::to_string(w) + " x " + std::to_string(h); };
    if (!target_depth_m.same_size(W, H) || target_depth_m.data == nullptr)
        throw calibration_error(where + "the target depth map is " +
                                size_text(target_depth_m.width, target_depth_m.height) +
                                ", the sweep's frames " + size_text(W, H));
    for (std::size_t f = 0; f < sweep.size(); ++f) {
        const sweep_frame& s = sweep[f];
        const std::string frame = where + "frame " + std::to_string(f) + " ";
        if (s.meta.width != W || s.meta.height != H)
            throw calibration_error(frame + "is " + size_text(s.meta.width, s.meta.height) +
                                    " pixels, the first frame " + size_text(W, H));
        if (s.meta.subframes.size() != subframes || s.values.size() != subframes)
            throw calibration_error(frame + "has " + std::to_string(s.meta.subframes.size()) +
                                    " subframes and " + std::to_string(s.values.size()) +
                                    " value images; the first frame has " +
                                    std::to_string(subframes) + " subframes");
        for (std::size_t j = 0; j < subframes; ++j) {
            if (!s.values[j].same_size(W, H))
                throw calibration_error(frame + "subframe " + std::to_string(j) + " values are " +
                                        size_text(s.values[j].width, s.values[j].height) +
                                        ", expected " + size_text(W, H));
            if (j < s.valid.size() && !s.valid[j].empty() && !s.valid[j].same_size(W, H))
                throw calibration_error(frame + "subframe " + std::to_string(j) +
                                        " valid mask is " +
                                        size_text(s.valid[j].width, s.valid[j].height) +
                                        ", expected " + size_text(W, H));
            if (j < s.variance.size() && !s.variance[j].empty() && !s.variance[j].same_size(W, H))
                throw calibration_error(frame + "subframe " + std::to_string(j) + " variance is " +
                                        size_text(s.variance[j].width, s.variance[j].height) +
                                        ", expected " + size_text(W, H));
        }
    }

    // nominal roles: the first frame with its own offsets removed
    capture_meta nominal = first.meta;
    for (auto& s : nominal.subframes) {
        s.phase_rad -= first.step.phase_offset_rad;
        s.sensor_frequency_hz -= first.step.frequency_offset_hz;
    }
    const plan_roles roles = find_roles(nominal);
    if (!roles.plan)
        throw calibration_error(
            where + "the first frame has no usable frequency plan: " + roles.plan_problem);
    if (roles.h0 < 0 || roles.m0 < 0 || roles.m90 < 0)
        throw calibration_error(where + "the first frame needs a heterodyne subframe at psi = 0 "
                                        "and homodyne subframes at psi = 0 and pi/2");
    const frequency_plan plan = *roles.plan;
    const bool quadrature = roles.h90 >= 0;
    std::vector<int> heterodynes{roles.h0};
    if (quadrature) heterodynes.push_back(roles.h90);

    // which frames do what
    const double df_tolerance_hz = 1e-6;
    std::vector<std::size_t> statics, dopplers;
    std::vector<double> offsets;
    for (std::size_t f = 0; f < sweep.size(); ++f) {
        if (std::fabs(sweep[f].step.frequency_offset_hz) <= df_tolerance_hz) {
            statics.push_back(f);
            offsets.push_back(wrap_phase(sweep[f].step.phase_offset_rad));
        } else {
            dopplers.push_back(f);
        }
    }
    std::sort(offsets.begin(), offsets.end());
    std::size_t distinct = 0;
    for (std::size_t i = 0; i < offsets.size(); ++i)
        if (i == 0 || offsets[i] - offsets[i - 1] > 1e-9) ++distinct;
    if (distinct > 1 && offsets.front() + two_pi - offsets.back() <= 1e-9) --distinct;
    const std::size_t needed =
        std::max<std::size_t>(static_cast<std::size_t>(polynomial_degree) + 1, 3);
    if (distinct < needed)
        throw calibration_error(where + "the sweep has " + std::to_string(distinct) +
                                " distinct phase offsets at zero frequency offset; a phase "
                                "polynomial of degree " +
                                std::to_string(polynomial_degree) + " needs at least " +
                                std::to_string(needed));
    if (dopplers.empty())
        throw calibration_error(where + "the sweep has no frame with a frequency offset other "
                                        "than zero: the Doppler response cannot be calibrated");

    const double w_g = plan.illumination_rad_s();
    const double range_m = plan.unambiguous_range_m();
    const std::size_t pixels = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
    const auto at = [W](int x, int y) {
        return static_cast<std::size_t>(y) * static_cast<std::size_t>(W) +
               static_cast<std::size_t>(x);
    };
    const auto m0 = static_cast<std::size_t>(roles.m0), m90 = static_cast<std::size_t>(roles.m90);
    auto usable = [&](const sweep_frame& s, int x, int y) {
        for (int j : {roles.h0, roles.h90, roles.m0, roles.m90}) {
            if (j < 0) continue;
            if (!detail::paper_valid(s, j, x, y)) return false;
            if (!std::isfinite(s.values[static_cast<std::size_t>(j)](x, y))) return false;
        }
        return !(s.values[m0](x, y) == 0.0f && s.values[m90](x, y) == 0.0f);
    };
    auto target_ok = [&](int x, int y) {
        const float d = target_depth_m(x, y);
        return std::isfinite(d) && d > 0.0f;
    };
    auto raw_phase = [&](const sweep_frame& s, int x, int y) {
        return homodyne_phase(s.values[m0](x, y), s.values[m90](x, y)).phase_rad;
    };
    // the phase the target truly has at the homodyne midpoint (see the header comment)
    auto true_phase = [&](const sweep_frame& s, int x, int y) {
        const double t_mid = s.meta.subframes[m0].start_s + 0.5 * s.meta.exposure_s;
        return wrap_phase(2.0 * w_g * static_cast<double>(target_depth_m(x, y)) / speed_of_light +
                          s.step.phase_offset_rad + two_pi * s.step.frequency_offset_hz * t_mid);
    };

    paper_fit out;
    paper_parameters& P = out.parameters;

    // 1. static offsets, pooled over the pixels, one per heterodyne subframe
    std::vector<static_offset_curve> curves;
    for (int hj : heterodynes) {
        std::vector<static_reading> readings;
        std::vector<double> phases;
        for (std::size_t f : statics)
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    const sweep_frame& s = sweep[f];
                    if (!usable(s, x, y)) continue;
                    readings.push_back({s.values[static_cast<std::size_t>(hj)](x, y),
                                        s.values[m0](x, y), s.values[m90](x, y)});
                    phases.push_back(raw_phase(s, x, y));
                }
        const double gap = fourier_series::largest_gap(phases);
        int order = std::max(static_offset_order, 0);
        if (gap > 0) order = std::min(order, static_cast<int>(std::floor(pi / gap * (1.0 + 1e-9))));
        order =
            std::min(order, static_cast<int>((readings.size() > 0 ? readings.size() - 1 : 0) / 2));
        if (order < 1)
            throw calibration_error(where + "the static offset of subframe " + std::to_string(hj) +
                                    " needs raw phases " +
                                    "around the whole circle: " + std::to_string(readings.size()) +
                                    " usable readings leave a gap of " + std::to_string(gap) +
                                    " rad (at most pi for one harmonic)");
        static_offset_options options;
        options.order = order;
        options.table_size = static_table_size;
        curves.push_back(static_offset_curve::fit(readings, options));
        paper_parameters::static_table t;
        t.subframe = hj;
        const auto& v = curves.back().table().values();
        t.per_magnitude.assign(v.begin(), v.end());
        P.static_offsets.push_back(std::move(t));
    }
    // the tables as the application will read them
    std::vector<static_offset_curve> applied;
    for (const auto& t : P.static_offsets)
        applied.emplace_back(detail::paper_table_of_nodes(t.per_magnitude));
    auto measured_velocity = [&](const sweep_frame& s, int x, int y, bool corrected) {
        const double a0 = s.values[m0](x, y), a90 = s.values[m90](x, y);
        double h0 = s.values[static_cast<std::size_t>(roles.h0)](x, y);
        if (corrected) h0 = applied[0].correct_heterodyne(h0, a0, a90);
        if (quadrature) {
            double h90 = s.values[static_cast<std::size_t>(roles.h90)](x, y);
            if (corrected) h90 = applied[1].correct_heterodyne(h90, a0, a90);
            return quadrature_velocity(plan, h0, h90, a0, a90);
        }
        return velocity_of_ratio(plan, heterodyne_ratio(h0, a0));
    };

    // 2. phase polynomial and fixed pattern, 3. Doppler gain, per pixel
    const int terms = polynomial_degree + 1;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    P.phase_polynomial = plane_stack<float>(
        terms, H, W, std::vector<float>(pixels * static_cast<std::size_t>(terms), nan));
    P.doppler_gain = image_buffer<float>(W, H, nan);
    out.fixed_pattern_rad = image_buffer<float>(W, H, nan);
    std::vector<double> measured, target;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (!target_ok(x, y)) continue;
            measured.clear();
            target.clear();
            double s_sin = 0.0, s_cos = 0.0;
            for (std::size_t f : statics) {
                if (!usable(sweep[f], x, y)) continue;
                const double m = raw_phase(sweep[f], x, y);
                const double t = true_phase(sweep[f], x, y);
                const double e = wrap_signed(m - t);
                measured.push_back(m);
                target.push_back(m - e); // the true phase, unwrapped next to the measured one
                s_sin += std::sin(e);
                s_cos += std::cos(e);
            }
            if (measured.size() < static_cast<std::size_t>(terms)) continue;
            std::vector<double> coefficients;
            try {
                coefficients = detail::paper_monomials_of_legendre(
                    phase_polynomial::fit(measured, target, polynomial_degree).legendre());
            } catch (const calibration_error&) {
                continue; // phases bunched: this pixel stays uncalibrated
            }
            double num = 0.0, den = 0.0;
            for (std::size_t f : dopplers) {
                const sweep_frame& s = sweep[f];
                if (!usable(s, x, y)) continue;
                const double vm = measured_velocity(s, x, y, true);
                if (!std::isfinite(vm)) continue;
                const double vt =
                    -speed_of_light * s.step.frequency_offset_hz / (2.0 * plan.illumination_hz());
                const double a0 = s.values[m0](x, y), a90 = s.values[m90](x, y);
                const double weight = quadrature ? a0 * a0 + a90 * a90 : a0 * a0;
                num += weight * vm * vt;
                den += weight * vm * vm;
            }
            if (!(den > 0)) continue;
            for (int i = 0; i < terms; ++i)
                P.phase_polynomial.plane(i)[at(x, y)] =
                    static_cast<float>(coefficients[static_cast<std::size_t>(i)]);
            P.doppler_gain(x, y) = static_cast<float>(num / den);
            out.fixed_pattern_rad(x, y) = static_cast<float>(std::atan2(s_sin, s_cos));
        }

    // residuals over the sweep
    calibration_residuals& R = out.residuals;
    R.rms_map = image_buffer<float>(W, H, nan);
    out.depth_rms_m = image_buffer<float>(W, H, nan);
    out.velocity_rms_mps = image_buffer<float>(W, H, nan);
    out.steps.resize(sweep.size());
    std::vector<double> step_d(sweep.size(), 0.0), step_v(sweep.size(), 0.0),
        step_d0(sweep.size(), 0.0), step_v0(sweep.size(), 0.0);
    std::vector<std::size_t> step_n(sweep.size(), 0);
    double sum_e2 = 0.0, sum_z2 = 0.0;
    std::size_t readings = 0, noise_readings = 0;
    bool noise_known = true;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (!std::isfinite(P.doppler_gain(x, y))) continue;
            ++R.pixels;
            const double gain = P.doppler_gain(x, y);
            double phase2 = 0.0, depth2 = 0.0, vel2 = 0.0;
            std::size_t n_static = 0, n_all = 0;
            for (std::size_t f = 0; f < sweep.size(); ++f) {
                const sweep_frame& s = sweep[f];
                if (!usable(s, x, y)) continue;
                const double raw = raw_phase(s, x, y);
                const double truth = true_phase(s, x, y);
                const double corrected =
                    wrap_phase(detail::paper_polynomial_at(P.phase_polynomial, x, y, raw));
                const double e_phase = wrap_signed(corrected - truth);
                const double e_depth = e_phase * range_m / two_pi;
                const double e_depth0 = wrap_signed(raw - truth) * range_m / two_pi;
                const double vt =
                    -speed_of_light * s.step.frequency_offset_hz / (2.0 * plan.illumination_hz());
                const double e_vel = gain * measured_velocity(s, x, y, true) - vt;
                const double e_vel0 = measured_velocity(s, x, y, false) - vt;
                depth2 += e_depth * e_depth;
                vel2 += e_vel * e_vel;
                ++n_all;
                step_d[f] += e_depth * e_depth;
                step_v[f] += e_vel * e_vel;
                step_d0[f] += e_depth0 * e_depth0;
                step_v0[f] += e_vel0 * e_vel0;
                ++step_n[f];
                if (std::fabs(s.step.frequency_offset_hz) > df_tolerance_hz) continue;
                phase2 += e_phase * e_phase;
                ++n_static;
                const double a0 = s.values[m0](x, y), a90 = s.values[m90](x, y);
                const double magnitude2 = a0 * a0 + a90 * a90;
                sum_e2 += magnitude2 * e_phase * e_phase;
                ++readings;
                const bool has_var = m0 < s.variance.size() && m90 < s.variance.size() &&
                                     !s.variance[m0].empty() && !s.variance[m90].empty();
                if (!has_var) {
                    noise_known = false;
                    continue;
                }
                // the variance of the homodyne phasor across its direction
                const double c = a0 * a0 / magnitude2, sn = a90 * a90 / magnitude2;
                const double var = s.variance[m0](x, y) * sn + s.variance[m90](x, y) * c;
                if (var > 0) {
                    sum_z2 += magnitude2 * e_phase * e_phase / var;
                    ++noise_readings;
                }
            }
            if (n_static > 0)
                R.rms_map(x, y) =
                    static_cast<float>(std::sqrt(phase2 / static_cast<double>(n_static)));
            if (n_all > 0) {
                out.depth_rms_m(x, y) =
                    static_cast<float>(std::sqrt(depth2 / static_cast<double>(n_all)));
                out.velocity_rms_mps(x, y) =
                    static_cast<float>(std::sqrt(vel2 / static_cast<double>(n_all)));
            }
        }
    if (R.pixels == 0)
        throw calibration_error(where +
                                "no pixel could be calibrated (each needs a target depth, " +
                                std::to_string(needed) +
                                " valid readings at zero frequency offset and one at another)");
    R.readings = readings;
    R.rms_e = readings > 0 ? std::sqrt(sum_e2 / static_cast<double>(readings)) : 0.0;
    R.normalised_rms = noise_known && noise_readings > 0
                           ? std::sqrt(sum_z2 / static_cast<double>(noise_readings))
                           : std::numeric_limits<double>::quiet_NaN();
    for (std::size_t f = 0; f < sweep.size(); ++f) {
        calibration_step& st = out.steps[f];
        st.phase_offset_rad = sweep[f].step.phase_offset_rad;
        st.frequency_offset_hz = sweep[f].step.frequency_offset_hz;
        const double n = static_cast<double>(step_n[f]);
        const double q = std::numeric_limits<double>::quiet_NaN();
        st.depth_rms_m = step_n[f] ? std::sqrt(step_d[f] / n) : q;
        st.velocity_rms_mps = step_n[f] ? std::sqrt(step_v[f] / n) : q;
        st.uncalibrated_depth_rms_m = step_n[f] ? std::sqrt(step_d0[f] / n) : q;
        st.uncalibrated_velocity_rms_mps = step_n[f] ? std::sqrt(step_v0[f] / n) : q;
    }
    return out;
}

/// Removes the static offset of heterodyne subframe `heterodyne_subframe`
/// from its demultiplexed readings, in place, before estimating:
/// h <- h - |M| o(phi), phi = atan2(-m90, m0) the frame's raw homodyne phase.
/// A pixel without light (m0 = m90 = 0) is left as it is; NaN stays NaN.
/// Throws calibration_error when the calibration has no table for that
/// subframe, domain_error when the images differ in size.
inline void apply_paper_static_offsets(const paper_parameters& parameters, int heterodyne_subframe,
                                       image_view<float> heterodyne, image_view<const float> m0,
                                       image_view<const float> m90) {
    const paper_parameters::static_table* table = nullptr;
    for (const auto& t : parameters.static_offsets)
        if (t.subframe == heterodyne_subframe) table = &t;
    if (!table)
        throw calibration_error("apply_paper_static_offsets: the calibration has no static offset "
                                "table for subframe " +
                                std::to_string(heterodyne_subframe));
    require_same_size(heterodyne, "apply_paper_static_offsets: heterodyne", m0, "homodyne psi = 0");
    require_same_size(heterodyne, "apply_paper_static_offsets: heterodyne", m90,
                      "homodyne psi = pi/2");
    const static_offset_curve curve(detail::paper_table_of_nodes(table->per_magnitude));
    for (int y = 0; y < heterodyne.height; ++y)
        for (int x = 0; x < heterodyne.width; ++x)
            heterodyne(x, y) =
                static_cast<float>(curve.correct_heterodyne(heterodyne(x, y), m0(x, y), m90(x, y)));
}

/// Corrects depth [m] and velocity [m/s] maps in place after estimating.
/// Depth: phase = wrap(depth 4 pi f_g / c), corrected by the pixel's
/// polynomial to wrap(sum_i c_i phase^i), and back to a depth in the same
/// ambiguity interval [n R, (n + 1) R), R = c / (2 f_g), as the input: a
/// correction across the wrap (a pixel whose phase reads just past 0 and is
/// truly just below 2 pi) moves the depth to the other end of that interval,
/// the same phase, never by a whole interval. Velocity: times the pixel's
/// Doppler gain. NaN stays NaN; an uncalibrated pixel (NaN coefficients or
/// gain) becomes NaN. Either map may be empty (not corrected). Throws
/// calibration_error when a non-empty map's size differs from the calibration's.
inline void apply_paper_response(const paper_parameters& parameters, double illumination_hz,
                                 image_view<float> depth_m, image_view<float> velocity_mps) {
    const auto& c = parameters.phase_polynomial;
    const auto& g = parameters.doppler_gain;
    auto check = [](const image_view<float>& v, int w, int h, const char* what) {
        if (!v.empty() && !v.same_size(w, h))
            throw calibration_error(std::string("apply_paper_response: the ") + what + " map is " +
                                    std::to_string(v.width) + " x " + std::to_string(v.height) +
                                    ", the calibration " + std::to_string(w) + " x " +
                                    std::to_string(h));
    };
    check(depth_m, c.width, c.height, "depth");
    check(velocity_mps, g.width, g.height, "velocity");
    if (!depth_m.empty()) {
        if (!(illumination_hz > 0))
            throw calibration_error("apply_paper_response: illumination frequency " +
                                    std::to_string(illumination_hz) + " Hz is not positive");
        if (c.planes < 1)
            throw calibration_error(
                "apply_paper_response: the calibration has no phase polynomial");
        const double range = speed_of_light / (2.0 * illumination_hz);
        for (int y = 0; y < depth_m.height; ++y)
            for (int x = 0; x < depth_m.width; ++x) {
                const double d = depth_m(x, y);
                if (!std::isfinite(d)) continue;
                const double interval = std::floor(d / range);
                const double phase = wrap_phase(two_pi * (d / range - interval));
                const double corrected = wrap_phase(detail::paper_polynomial_at(c, x, y, phase));
                depth_m(x, y) = static_cast<float>((interval + corrected / two_pi) * range);
            }
    }
    if (!velocity_mps.empty())
        for (int y = 0; y < velocity_mps.height; ++y)
            for (int x = 0; x < velocity_mps.width; ++x)
                velocity_mps(x, y) = static_cast<float>(velocity_mps(x, y) * g(x, y));
}

} // namespace dtof
