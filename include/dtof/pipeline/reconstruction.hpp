#pragma once
// What dtof::reconstruct returns: the maps, the per-pixel uncertainty and
// reason, and a report of what was done and why (docs/pipeline.md).
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "../core/maps.hpp"
#include "../core/plan.hpp"
#include "../core/reason.hpp"
#include "estimator.hpp"
#include "noise.hpp"

namespace dtof {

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
};

/// What the denoiser did.
struct denoise_report {
    bool applied = false;
    /// True: pooled (velocity and depth from the measurements of similar
    /// pixels, sigma maps of the pooled values); false: binning non-local
    /// means of the velocity map (sigma maps of the raw estimate).
    bool pooled = false;
    double noise_sigma_mps = 0.0;     ///< at the reference amplitude, estimated from the map
    double reference_amplitude = 0.0; ///< [electrons per second]
};

/// Whether the velocity map is limited by noise (pipeline/noise_limit.hpp):
/// the median predicted sigma against the speeds present, both over the same
/// valid pixels with a finite sigma.
struct velocity_noise_report {
    std::size_t pixels = 0;      ///< valid pixels with a finite velocity sigma
    double median_sigma_mps = 0; ///< median predicted 1-sigma over them [m/s]
    /// RMS of the true speeds, estimated as sqrt(max(0, mean(v^2 - sigma^2)))
    /// over them (E[v_est^2] = v^2 + sigma^2 for an unbiased estimate) [m/s].
    double speed_rms_mps = 0;
    /// The smallest speed_rms_mps the noise resolves: one standard error of
    /// the estimate, (2 / pixels)^(1/4) median_sigma_mps [m/s].
    double resolution_mps = 0;
    bool noise_limited = false; ///< median_sigma_mps > speed_rms_mps
    bool of_denoised = false;   ///< the numbers describe the denoised map (else the raw one)
};

/// Wall-clock seconds per stage.
struct stage_timings {
    double demultiplex = 0, noise = 0, align = 0, estimate = 0, denoise = 0, total = 0;
};

/// The maps (velocity_depth_maps: velocity [m/s, towards the camera
/// positive], depth [m, at reference_time_s], amplitude [electrons per
/// second, the model's a]; NaN where reason != ok) and everything else a
/// reconstruction found out.
struct reconstruction : velocity_depth_maps {
    /// 1-sigma of the raw estimate at each valid pixel, from the noise model
    /// and the estimator actually used (delta method for the closed forms,
    /// the fit's covariance for the fit); NaN where invalid, +inf where the
    /// data do not determine it. After the pooled denoiser they describe the
    /// pooled values (sigma_describes_denoised); after binning non-local means
    /// they still describe the raw estimate: see docs/pipeline.md.
    image_buffer<float> velocity_sigma_mps, depth_sigma_m;
    bool sigma_describes_denoised = false;
    image_buffer<pixel_reason> reason;
    std::array<std::size_t, pixel_reason_count> counts{};

    estimator_kind requested = estimator_kind::automatic;
    estimator_kind used = estimator_kind::automatic;
    std::string choice;                ///< why this estimator
    std::vector<std::string> warnings; ///< assumptions the chosen estimator violates
    /// What the calibration changed, empty without one.
    std::vector<std::string> calibration_applied;
    /// Options that were asked for but could not be applied, and why.
    std::vector<std::string> not_applied;
    frequency_plan plan{};
    noise_model noise;         ///< where the noise sigmas came from
    bool used_kernels = false; ///< the closed forms ran in the SIMD kernels
    stage_timings seconds;
    alignment_report alignment;
    denoise_report denoising;
    /// The velocity before denoising (empty unless denoised); NaN where invalid.
    image_buffer<float> raw_velocity_mps;
    /// Set by reconstruct; a warning is added when noise_limited.
    velocity_noise_report velocity_noise;

    std::size_t valid() const { return counts[0]; }
};

} // namespace dtof
