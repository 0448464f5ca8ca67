#pragma once
// Which subframe plays which part for the closed-form estimators, and whether
// those closed forms are exact for a capture (docs/pipeline.md, "What auto
// picks"): sinusoidal signals, every subframe they use starting at the same
// time, and the heterodyne generator phase-synchronous with the exposure,
// (f_h - f_g) t_j an integer. Otherwise only the model fit is exact.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "../core/capture.hpp"
#include "../core/plan.hpp"
#include "../estimate/phase.hpp"

namespace dtof {

/// The subframes the closed forms need, found by frequency and phase.
struct plan_roles {
    int h0 = -1, h90 = -1, m0 = -1, m90 = -1; ///< indices into meta.subframes, -1 absent
    std::optional<frequency_plan> plan;       ///< from f_g and the (single) heterodyne frequency
    std::string plan_problem;                 ///< why there is no plan, if there is none
};

/// Whether a closed form is exact for this capture; the reason if not.
struct closed_form_check {
    bool exact = false;
    std::string reason;
};

namespace detail {

inline constexpr double relative_frequency_tolerance = 1e-9;
inline constexpr double phase_tolerance_rad = 1e-9;
/// Cycles by which (f_h - f_g) t_j may miss an integer and still count as
/// phase-synchronous (the ratio then errs by about 2 pi times this, relative).
inline constexpr double sync_tolerance_cycles = 1e-7;

inline bool same_frequency(double a, double b) {
    return std::fabs(a - b) <= relative_frequency_tolerance * std::fabs(b);
}

/// 0 for psi ~ 0, 1 for psi ~ pi/2, -1 otherwise.
inline int quarter_of(double psi) {
    const double w = wrap_phase(psi);
    if (w < phase_tolerance_rad || two_pi - w < phase_tolerance_rad) return 0;
    if (std::fabs(w - pi / 2) < phase_tolerance_rad) return 1;
    return -1;
}

/// Whether the signal is a pure cosine of phase 0.
inline bool pure_fundamental(const std::vector<harmonic>& hs) {
    double fundamental = 0.0;
    for (std::size_t n = 0; n < hs.size(); ++n) {
        if (hs[n].amplitude == 0.0) continue;
        if (n != 0 || std::fabs(std::remainder(hs[n].phase_rad, two_pi)) > phase_tolerance_rad)
            return false;
        fundamental = hs[n].amplitude;
    }
    return fundamental != 0.0;
}

} // namespace detail

/// Whether subframe j is homodyne (sensor at the illumination frequency).
inline bool is_homodyne(const capture_meta& meta, std::size_t j) {
    return detail::same_frequency(meta.subframes[j].sensor_frequency_hz, meta.illumination_hz);
}

inline plan_roles find_roles(const capture_meta& meta) {
    plan_roles r;
    std::optional<double> f_h;
    for (std::size_t j = 0; j < meta.subframes.size(); ++j) {
        const auto& s = meta.subframes[j];
        const bool homodyne = is_homodyne(meta, j);
        if (!homodyne) {
            if (f_h && !detail::same_frequency(s.sensor_frequency_hz, *f_h)) {
                r.plan_problem = "subframes " + std::to_string(j) +
                                 " and an earlier one use different heterodyne frequencies (" +
                                 std::to_string(s.sensor_frequency_hz) + " Hz and " +
                                 std::to_string(*f_h) +
                                 " Hz); one plan has one heterodyne frequency";
                return r;
            }
            f_h = s.sensor_frequency_hz;
        }
        const int q = detail::quarter_of(s.phase_rad);
        int* slot = nullptr;
        if (q == 0) slot = homodyne ? &r.m0 : &r.h0;
        if (q == 1) slot = homodyne ? &r.m90 : &r.h90;
        if (slot && *slot < 0) *slot = static_cast<int>(j);
    }
    if (!f_h) {
        r.plan_problem =
            "no heterodyne subframe (every sensor frequency equals the illumination frequency " +
            std::to_string(meta.illumination_hz) + " Hz): velocity cannot be measured";
        return r;
    }
    try {
        r.plan = plan_from_frequencies(meta.illumination_hz, *f_h, meta.exposure_s);
    } catch (const plan_error& e) {
        r.plan_problem = e.what();
    }
    return r;
}

inline closed_form_check check_closed_form(const capture_meta& meta, const plan_roles& roles,
                                           bool quadrature) {
    if (!roles.plan) return {false, roles.plan_problem};
    std::vector<int> used{roles.h0, roles.m0, roles.m90};
    if (quadrature) used.push_back(roles.h90);
    for (int j : used)
        if (j < 0)
            return {false,
                    quadrature
                        ? "the quadrature closed form needs heterodyne and homodyne subframes at "
                          "psi = 0 and pi/2"
                        : "the ratio closed form needs a heterodyne subframe at psi = 0 and "
                          "homodyne subframes at psi = 0 and pi/2"};
    if (!detail::pure_fundamental(meta.illumination_harmonics) ||
        !detail::pure_fundamental(meta.sensor_harmonics))
        return {
            false,
            "the signals have harmonics (or phase offsets): the closed forms assume pure cosines"};
    const double t0 = meta.subframes[static_cast<std::size_t>(used[0])].start_s;
    for (int j : used)
        if (meta.subframes[static_cast<std::size_t>(j)].start_s != t0)
            return {false, "the subframes start at different times (the scene moves between them)"};
    const auto& plan = *roles.plan;
    for (int j : used) {
        const auto u = static_cast<std::size_t>(j);
        if (is_homodyne(meta, u)) continue;
        // beat cycles (f_h - f_g) t_j with f_h - f_g = (l - k) / T
        const double cycles =
            static_cast<double>(plan.offset()) * meta.subframes[u].start_s / plan.exposure_s();
        if (std::fabs(cycles - std::nearbyint(cycles)) > detail::sync_tolerance_cycles)
            return {false, "the heterodyne generator is not phase-synchronous with the exposure: "
                           "(f_h - f_g) t = " +
                               std::to_string(cycles) + " cycles is not an integer"};
    }
    return {true,
            quadrature
                ? "simultaneous, phase-synchronous quadrature subframes: the closed form is exact"
                : "simultaneous, phase-synchronous subframes: the exact ratio inversion holds"};
}

} // namespace dtof
