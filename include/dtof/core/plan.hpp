#pragma once
// The orthogonal frequency plan (model.md, "Orthogonal frequency design"):
// illumination f_g = k / T and heterodyne sensor frequency f_h = l / T, k != l,
// so that every low-frequency product of a static scene integrates to zero over
// one exposure T. A plan is a structural value: it can be a template argument,
// and kernels that take it fold its constants.
#include <cmath>
#include <cstdint>
#include <string>

#include "constants.hpp"
#include "error.hpp"
#include "units.hpp"

namespace dtof {

/// Largest |l - k| the ratio model is used for. The heterodyne response falls
/// as 1 / (pi |l - k|) (model.md, the ratio), so a larger offset only loses
/// signal; raise the exposure instead.
inline constexpr std::int64_t max_heterodyne_offset = 16;

struct frequency_plan {
    std::int64_t k = 0;           ///< illumination periods per exposure
    std::int64_t l = 0;           ///< heterodyne sensor periods per exposure
    std::int64_t exposure_ps = 0; ///< exposure T in picoseconds

    constexpr double exposure_s() const { return static_cast<double>(exposure_ps) * 1e-12; }
    constexpr std::int64_t offset() const { return l - k; }
    /// f_g = k / T [Hz]
    constexpr double illumination_hz() const { return static_cast<double>(k) / exposure_s(); }
    /// f_h = l / T [Hz]
    constexpr double heterodyne_hz() const { return static_cast<double>(l) / exposure_s(); }
    /// w_g = 2 pi f_g [rad/s]
    constexpr double illumination_rad_s() const { return two_pi * illumination_hz(); }
    /// D = 2 pi (l - k) / T [rad/s], the heterodyne beat.
    constexpr double beat_rad_s() const {
        return two_pi * static_cast<double>(l - k) / exposure_s();
    }
    /// d(dw)/dv = 2 w_g / c [rad/s per m/s] (round trip, co-located source).
    constexpr double doppler_shift_per_mps() const {
        return 2.0 * illumination_rad_s() / speed_of_light;
    }
    /// Doppler shift dw [rad/s] of radial velocity v [m/s, towards the camera positive].
    constexpr double doppler_shift(double v_mps) const { return v_mps * doppler_shift_per_mps(); }
    /// Velocity [m/s] of a Doppler shift dw [rad/s].
    constexpr double velocity_of_shift(double dw) const { return dw / doppler_shift_per_mps(); }
    /// Slope dr/dv of the heterodyne/homodyne ratio at v = 0 [1 per m/s]; negative
    /// for l > k because r = -dw / (D - dw).
    constexpr double ratio_per_mps() const { return -doppler_shift_per_mps() / beat_rad_s(); }
    /// Noise-free ratio r = h / m of radial velocity v (exact, sinusoidal signals).
    constexpr double ratio_of_velocity(double v_mps) const {
        const double dw = doppler_shift(v_mps);
        return -dw / (beat_rad_s() - dw);
    }
    /// Depth range before the phase wraps, c / (2 f_g) [m].
    constexpr double unambiguous_range_m() const {
        return speed_of_light / (2.0 * illumination_hz());
    }
    /// Smallest speed [m/s] at which the linear formula dw = -r D errs by `relative`
    /// (its relative error is exactly |r|; towards the camera is the earlier side).
    constexpr double linear_error_speed_mps(double relative = 0.01) const {
        const double D = beat_rad_s() < 0 ? -beat_rad_s() : beat_rad_s();
        return relative * D / (1.0 + relative) / doppler_shift_per_mps();
    }
    /// Per-pixel velocity precision [m/s] of one heterodyne/homodyne pair with
    /// `electrons_per_bucket` in each bucket (Poisson-limited, so sigma(A - B) =
    /// sqrt(2 E)) and a homodyne signal |m| = contrast * E at its best phase
    /// (model.md, "The physical limit": sigma_v = sigma_r c |l - k| / (2 f_g T)).
    double velocity_sigma_mps(double electrons_per_bucket, double contrast = 1.0) const {
        const double sigma_r = std::sqrt(2.0 * electrons_per_bucket) / (contrast * electrons_per_bucket);
        const double per_ratio = speed_of_light * std::fabs(static_cast<double>(l - k)) /
                                 (2.0 * illumination_hz() * exposure_s());
        return sigma_r * per_ratio;
    }

    friend constexpr bool operator==(const frequency_plan&, const frequency_plan&) = default;
};

/// Why a requested plan is not usable. One value per failure mode; `ok` otherwise.
enum class plan_status {
    ok,
    exposure_not_positive,
    frequency_not_positive,
    shorter_than_one_period,
    snapped_beyond_tolerance,
    illumination_not_integer,
    heterodyne_not_integer,
    offset_zero,
    offset_unsupported,
};

struct plan_outcome {
    frequency_plan plan{};
    plan_status status = plan_status::ok;
    double snap_relative = 0.0; ///< |f_requested - f_g| / f_requested
};

namespace detail {
constexpr double fabs_c(double x) { return x < 0 ? -x : x; }
constexpr bool finite_c(double x) { return x == x && x - x == 0.0; }
} // namespace detail

/// Snaps an illumination frequency to the nearest k / T and places the
/// heterodyne frequency at (k + offset) / T. Usable in constant expressions.
constexpr plan_outcome evaluate_design(double frequency_hz, double exposure_s,
                                       std::int64_t offset = 1, double snap_tolerance = 1e-4) {
    plan_outcome out{};
    if (!detail::finite_c(exposure_s) || exposure_s <= 0) {
        out.status = plan_status::exposure_not_positive;
        return out;
    }
    if (!detail::finite_c(frequency_hz) || frequency_hz <= 0) {
        out.status = plan_status::frequency_not_positive;
        return out;
    }
    const std::int64_t T_ps = detail::round_to_int64(exposure_s * 1e12);
    const double T = static_cast<double>(T_ps) * 1e-12;
    const double periods = frequency_hz * T;
    if (periods < 0.5) {
        out.status = plan_status::shorter_than_one_period;
        return out;
    }
    const std::int64_t k = detail::round_to_int64(periods);
    out.plan = frequency_plan{k, k + offset, T_ps};
    out.snap_relative = detail::fabs_c(frequency_hz - out.plan.illumination_hz()) / frequency_hz;
    if (offset == 0)
        out.status = plan_status::offset_zero;
    else if (offset > max_heterodyne_offset || offset < -max_heterodyne_offset || k + offset < 1)
        out.status = plan_status::offset_unsupported;
    else if (out.snap_relative > snap_tolerance)
        out.status = plan_status::snapped_beyond_tolerance;
    return out;
}

/// Checks a plan given by its two frequencies (a plan read from a file, or one
/// set by hand): f_g T and f_h T must be integers to `clock_tolerance` relative.
constexpr plan_outcome evaluate_frequencies(double illumination_hz, double heterodyne_hz,
                                            double exposure_s, double clock_tolerance = 1e-9) {
    plan_outcome out{};
    if (!detail::finite_c(exposure_s) || exposure_s <= 0) {
        out.status = plan_status::exposure_not_positive;
        return out;
    }
    if (!detail::finite_c(illumination_hz) || illumination_hz <= 0 ||
        !detail::finite_c(heterodyne_hz) || heterodyne_hz <= 0) {
        out.status = plan_status::frequency_not_positive;
        return out;
    }
    const std::int64_t T_ps = detail::round_to_int64(exposure_s * 1e12);
    const double T = static_cast<double>(T_ps) * 1e-12;
    const double kf = illumination_hz * T, lf = heterodyne_hz * T;
    if (kf < 0.5 || lf < 0.5) {
        out.status = plan_status::shorter_than_one_period;
        return out;
    }
    const std::int64_t k = detail::round_to_int64(kf), l = detail::round_to_int64(lf);
    out.plan = frequency_plan{k, l, T_ps};
    if (detail::fabs_c(kf - static_cast<double>(k)) > clock_tolerance * kf)
        out.status = plan_status::illumination_not_integer;
    else if (detail::fabs_c(lf - static_cast<double>(l)) > clock_tolerance * lf)
        out.status = plan_status::heterodyne_not_integer;
    else if (k == l)
        out.status = plan_status::offset_zero;
    else if (l - k > max_heterodyne_offset || k - l > max_heterodyne_offset)
        out.status = plan_status::offset_unsupported;
    return out;
}

/// What to change, for each failure mode.
inline std::string describe(plan_status s) {
    switch (s) {
    case plan_status::ok: return "the plan is valid";
    case plan_status::exposure_not_positive: return "the exposure must be a positive, finite number of seconds";
    case plan_status::frequency_not_positive: return "frequencies must be positive, finite numbers of hertz";
    case plan_status::shorter_than_one_period:
        return "the exposure holds less than one modulation period: raise the frequency or the exposure";
    case plan_status::snapped_beyond_tolerance:
        return "the illumination frequency is not close to an integer multiple of 1/T: choose f = k/T, "
               "adjust the exposure, or widen the snap tolerance";
    case plan_status::illumination_not_integer:
        return "illumination frequency times exposure (k = f_g T) is not an integer: set f_g = k/T";
    case plan_status::heterodyne_not_integer:
        return "heterodyne frequency times exposure (l = f_h T) is not an integer: set f_h = l/T";
    case plan_status::offset_zero:
        return "k == l: the heterodyne frequency equals the illumination frequency; use an offset l - k != 0";
    case plan_status::offset_unsupported:
        return "the heterodyne offset |l - k| must be between 1 and " + std::to_string(max_heterodyne_offset) +
               " (and l >= 1): the ratio signal falls as 1/|l - k|; lengthen the exposure instead";
    }
    return "unknown plan status";
}

/// Run-time design with errors instead of assertions (the same rules as `design`).
inline frequency_plan make_plan(double frequency_hz, double exposure_s, std::int64_t offset = 1,
                                double snap_tolerance = 1e-4) {
    const auto o = evaluate_design(frequency_hz, exposure_s, offset, snap_tolerance);
    if (o.status != plan_status::ok)
        throw plan_error("frequency plan (f = " + std::to_string(frequency_hz) + " Hz, T = " +
                         std::to_string(exposure_s) + " s, offset " + std::to_string(offset) +
                         "): " + describe(o.status));
    return o.plan;
}

/// Run-time check of a plan given by its frequencies, e.g. read from a capture.
inline frequency_plan plan_from_frequencies(double illumination_hz, double heterodyne_hz,
                                            double exposure_s, double clock_tolerance = 1e-9) {
    const auto o = evaluate_frequencies(illumination_hz, heterodyne_hz, exposure_s, clock_tolerance);
    if (o.status != plan_status::ok)
        throw plan_error("frequency plan (f_g = " + std::to_string(illumination_hz) +
                         " Hz, f_h = " + std::to_string(heterodyne_hz) + " Hz, T = " +
                         std::to_string(exposure_s) + " s): " + describe(o.status));
    return o.plan;
}

/// Compile-time design: snaps `F` to k / T and fails to compile, with one
/// message per failure mode, when the plan is not usable.
///     constexpr auto plan = dtof::design<dtof::mhz(30), dtof::ms(1.5)>();
template <hertz F, duration T, std::int64_t Offset = 1, tolerance SnapTolerance = ppm(100)>
consteval frequency_plan design() {
    constexpr plan_outcome o = evaluate_design(F.value(), T.value(), Offset, SnapTolerance.value());
    static_assert(o.status != plan_status::exposure_not_positive,
                  "dtof::design: the exposure T must be positive");
    static_assert(o.status != plan_status::frequency_not_positive,
                  "dtof::design: the illumination frequency must be positive");
    static_assert(o.status != plan_status::shorter_than_one_period,
                  "dtof::design: the exposure holds less than one period; raise the frequency or T");
    static_assert(o.status != plan_status::offset_zero,
                  "dtof::design: Offset = l - k is 0, so k == l and the heterodyne subframe is "
                  "homodyne; use Offset = 1");
    static_assert(o.status != plan_status::offset_unsupported,
                  "dtof::design: |Offset| = |l - k| must be 1..16 and l >= 1 for the ratio model; "
                  "lengthen the exposure instead of raising the offset");
    static_assert(o.status != plan_status::snapped_beyond_tolerance,
                  "dtof::design: snapping F to k/T moves it by more than SnapTolerance; pick F "
                  "closer to k/T, change T, or widen SnapTolerance");
    return o.plan;
}

/// Compile-time check of a plan given by both frequencies: k = Fg T and l = Fh T
/// must be integers (to 1 ppb), k != l, and |l - k| within the ratio model.
template <hertz Fg, hertz Fh, duration T>
consteval frequency_plan exact_plan() {
    constexpr plan_outcome o = evaluate_frequencies(Fg.value(), Fh.value(), T.value());
    static_assert(o.status != plan_status::exposure_not_positive,
                  "dtof::exact_plan: the exposure T must be positive");
    static_assert(o.status != plan_status::frequency_not_positive,
                  "dtof::exact_plan: both frequencies must be positive");
    static_assert(o.status != plan_status::shorter_than_one_period,
                  "dtof::exact_plan: the exposure holds less than one period");
    static_assert(o.status != plan_status::illumination_not_integer,
                  "dtof::exact_plan: k = Fg * T is not an integer; set Fg to k/T for an integer k");
    static_assert(o.status != plan_status::heterodyne_not_integer,
                  "dtof::exact_plan: l = Fh * T is not an integer; set Fh to l/T for an integer l");
    static_assert(o.status != plan_status::offset_zero,
                  "dtof::exact_plan: k == l; the heterodyne frequency must differ from Fg by n/T");
    static_assert(o.status != plan_status::offset_unsupported,
                  "dtof::exact_plan: |l - k| must be 1..16 for the ratio model");
    return o.plan;
}

/// Per-pixel velocity precision of a plan is also available without a plan object.
constexpr double doppler_shift(double v_mps, double illumination_hz) {
    return 2.0 * two_pi * illumination_hz * v_mps / speed_of_light;
}

} // namespace dtof
