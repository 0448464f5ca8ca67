#pragma once
// From a capture to velocity, depth and amplitude maps: demultiplex every
// subframe through the capture's layout policy, pick the estimator that is
// exact for the capture's plan and timing, and mark the pixels that cannot be
// trusted (with the reason).
//
// `automatic` chooses:
//  - the closed forms (exact ratio inversion, or quadrature when the capture
//    has heterodyne and homodyne at psi = 0 and pi/2) when they are exact:
//    sinusoidal signals, every subframe they use starting at the same time,
//    and the heterodyne generator phase-synchronous, (f_h - f_g) t_j an integer;
//  - otherwise the per-pixel model fit of the exact forward model (any
//    timing, any harmonics), which reports ambiguous pixels instead of
//    choosing one of several exact solutions.
//
// Optionally, before estimating, every subframe exposed at another time than
// the reference subframe is warped onto it by a dense flow on the intensity
// planes (dtof/align, docs/alignment.md), and after estimating the velocity
// map is denoised (dtof/denoise, docs/calibration.md).
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dtof/align/subframe.hpp"
#include "dtof/core/capture.hpp"
#include "dtof/core/plan.hpp"
#include "dtof/denoise/velocity.hpp"
#include "dtof/io/capture.hpp"

namespace dtof::tool {

enum class estimator_kind { automatic, ratio, linear, quadrature, fit };

std::string to_string(estimator_kind e);
estimator_kind estimator_of(const std::string& name); ///< throws dtof::domain_error

/// Why a pixel has no value (one per pixel; the first that applies).
enum class pixel_reason : std::uint8_t {
    ok = 0,
    no_data,       ///< a subframe could not be recovered there (outside sensor 1, not finite)
    saturated,     ///< a bucket reached the full well in some subframe
    low_signal,    ///< the estimator's denominator is below min_snr noise sigmas (or exactly 0)
    ambiguous,     ///< several (velocity, depth) explain the measurements
    not_converged, ///< the fit found no solution within the noise
    out_of_range,  ///< |v| above max_speed_mps (or the ratio at its pole)
};
inline constexpr int pixel_reason_count = 7;
const char* to_string(pixel_reason r);

struct reconstruct_options {
    estimator_kind estimator = estimator_kind::automatic;
    /// A pixel is low_signal when its denominator magnitude is below
    /// min_snr times the noise sigma of A - B (shot noise from the intensity
    /// planes, plus read noise when meta.json's "sensor" says it). Without
    /// intensity planes, or for a simulation that says "noise": false, the
    /// data count as exact: only a zero denominator is low_signal, and the
    /// fit accepts only solutions that explain the data exactly.
    double min_snr = 3.0;
    double max_speed_mps = 150.0;         ///< the fit's search range, and the out_of_range limit
    int threads = 0;                      ///< 0: std::thread::hardware_concurrency()
    std::function<void(double)> progress; ///< fraction done, may be empty
    /// Warp the subframes onto the reference subframe (reference_subframe())
    /// before estimating; needs the capture's intensity planes (align_error
    /// without them). Pixels without a source in some subframe are no_data.
    bool align = false;
    alignment_options alignment{};
    /// Denoise the velocity map after estimating (amplitude and depth as guides).
    bool denoise = false;
    velocity_denoise_options denoising{};
};

/// The subframes the closed forms need, found by frequency and phase.
struct plan_roles {
    int h0 = -1, h90 = -1, m0 = -1, m90 = -1; ///< indices into meta.subframes, -1 absent
    std::optional<frequency_plan> plan;       ///< from f_g and the (single) heterodyne frequency
    std::string plan_problem;                 ///< why there is no plan, if there is none
};
plan_roles find_roles(const capture_meta& meta);

/// Whether the closed form for `roles` is exact for this capture; the reason if not.
struct closed_form_check {
    bool exact = false;
    std::string reason;
};
closed_form_check check_closed_form(const capture_meta& meta, const plan_roles& roles,
                                    bool quadrature);

/// What the alignment did, per subframe (meta.subframes order).
struct alignment_report {
    bool applied = false;
    int reference = -1; ///< the subframe the others were warped onto
    struct entry {
        int subframe = 0;
        bool warped = false;             ///< false: exposed with the reference, or not used
        double mean_displacement_px = 0; ///< [pixels], over pixels with a source
        double max_displacement_px = 0;  ///< [pixels]
        std::size_t dropped = 0;         ///< reference pixels without a source
    };
    std::vector<entry> subframes;
    double seconds = 0.0;
};

/// What the denoiser did.
struct denoise_report {
    bool applied = false;
    double noise_sigma_mps = 0.0;     ///< at the reference amplitude, estimated from the map
    double reference_amplitude = 0.0; ///< [electrons per second]
    double seconds = 0.0;
};

struct reconstruction {
    int width = 0, height = 0;
    std::vector<float> velocity_mps, depth_m, amplitude;
    std::vector<pixel_reason> reason;
    std::array<std::size_t, pixel_reason_count> counts{};
    estimator_kind requested = estimator_kind::automatic;
    estimator_kind used = estimator_kind::automatic;
    std::string choice;                ///< why this estimator
    std::vector<std::string> warnings; ///< assumptions the chosen estimator violates
    frequency_plan plan{};
    double noise_read_e = 0.0; ///< read noise used in the noise model [electrons]
    double seconds = 0.0;      ///< estimation time (alignment and denoising included)
    alignment_report alignment;
    denoise_report denoising;
    /// The velocity before denoising (empty unless denoised); NaN where invalid.
    std::vector<float> raw_velocity_mps;
    std::size_t valid() const { return counts[0]; }
};

/// Reconstructs a capture. `extra` holds meta.json's keys outside the format
/// (the simulator's "sensor" description). Throws dtof::error (io_error,
/// layout_error, plan_error, domain_error) when the capture cannot be used.
reconstruction reconstruct(const capture& cap, const nlohmann::json& extra,
                           const reconstruct_options& options);

/// Error statistics of estimate - truth over pixels valid in both.
struct error_stats {
    std::size_t count = 0;
    double median_abs = 0.0, rmse = 0.0, p95_abs = 0.0, median = 0.0, max_abs = 0.0;
};
struct truth_comparison {
    error_stats velocity, depth;
    std::size_t truth_pixels = 0; ///< pixels where the truth has a surface
    std::size_t valid_pixels = 0; ///< of those, valid in the result
    double valid_fraction() const {
        return truth_pixels ? static_cast<double>(valid_pixels) / static_cast<double>(truth_pixels)
                            : 0.0;
    }
};
truth_comparison compare(const reconstruction& r, const io::capture_truth& truth);
/// The same for the velocity before denoising (r.raw_velocity_mps; the final one without it).
truth_comparison compare_before_denoising(const reconstruction& r, const io::capture_truth& truth);
error_stats stats_of(std::vector<double> errors);

/// The table `dtof reconstruct` prints.
std::string format_comparison(const truth_comparison& c);
/// result.json's content.
nlohmann::json describe(const reconstruction& r, const reconstruct_options& o,
                        const std::optional<truth_comparison>& c);

} // namespace dtof::tool
