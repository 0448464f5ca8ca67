#pragma once
// What dtof::reconstruct is asked to do (docs/pipeline.md, "Options").
#include <functional>
#include <string>

#include "../align/subframe.hpp"
#include "../calibrate/calibration.hpp"
#include "../core/error.hpp"
#include "../denoise/pooled.hpp"
#include "../denoise/velocity.hpp"
#include "estimator.hpp"

namespace dtof {

/// Which denoiser `denoise` runs (docs/denoising.md).
enum class denoise_method {
    /// pooled where the estimator is a closed form (ratio, quadrature) and the
    /// capture's noise is known, else binning_nlm
    automatic,
    pooled,      ///< pool the raw measurements of similar pixels, then estimate
    binning_nlm, ///< binning non-local means of the velocity map
};

struct reconstruct_options {
    estimator_kind estimator = estimator_kind::automatic;
    /// A pixel is low_signal when the estimator's denominator magnitude is
    /// below min_snr times its noise sigma (the noise model of the capture:
    /// intensity planes, or estimated from the data). Not applied (and said
    /// so in the report) when the capture is exact or no noise is known.
    double min_snr = 3.0;
    double max_speed_mps = 150.0; ///< the fit's search range, and the out_of_range limit
    int threads = 0;              ///< 0: std::thread::hardware_concurrency()
    /// The model fit through the reference implementation (pixel_fitter, the
    /// forward model at every step) instead of its tables (tabulated_fitter):
    /// the same decisions, ~100x slower; for checking and timing.
    bool reference_fit = false;
    /// Fraction done, called on the calling thread only; may be empty.
    std::function<void(double)> progress;
    /// Warp the subframes onto the reference subframe (reference_subframe())
    /// before estimating; needs the capture's intensity planes (align_error
    /// without them). Pixels without a source in some subframe are no_data.
    bool align = false;
    alignment_options alignment{};
    /// Denoise after estimating (amplitude and depth as guides).
    bool denoise = false;
    /// pooled needs the ratio or quadrature estimator, a known noise and no
    /// calibration; where it cannot run, binning_nlm runs (said in not_applied).
    denoise_method denoiser = denoise_method::automatic;
    velocity_denoise_options denoising{}; ///< binning_nlm's settings
    pooled_options pooling{};             ///< pooled's settings
    /// The rig's calibration (docs/calibration.md), or none. Not owned: it must
    /// outlive the call. A calibration for another size, layout or plan is a
    /// calibration_error.
    const dtof::calibration* calibration = nullptr;
};

} // namespace dtof
