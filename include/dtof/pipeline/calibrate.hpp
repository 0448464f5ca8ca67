#pragma once
// Fitting a calibration from a sweep of a static target (docs/calibration.md):
// captures of a flat target at a known distance, the generator's sensor
// modulation stepped in phase (emulating depths) and frequency (a sensor
// frequency offset df on a static target is exactly a radial velocity
// v = -c df / (2 f_g), harmonics included).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "../calibrate/calibration.hpp"
#include "../core/capture.hpp"
#include "../core/view.hpp"

namespace dtof {

struct calibrate_options {
    calibration_method method = calibration_method::rig_model;
    /// rig_model: correlation harmonics fitted (1 .. 9). The sweep must
    /// separate them: see docs/calibration.md, "How many phase steps".
    int harmonics = 5;
    /// paper: degree of the per-pixel phase polynomial (the paper: 5).
    int polynomial_degree = 5;
    /// A sweep whose readings the calibration leaves further from their
    /// prediction than this many noise sigmas (RMS) is refused: the target moved,
    /// or the rig is not what the model can describe.
    double max_normalised_rms = 4.0;
    int threads = 0; ///< 0: one per core
    /// Written into the calibration; empty: the current UTC time.
    std::string created_utc;
};


/// Fits a calibration from `sweep` (capture folders of a static target, read
/// by io::read_capture) and the target's distance along every pixel's ray
/// [m] (`target_depth_m`, W x H). Throws calibration_error when the sweep
/// cannot determine what the method fits (too few distinct phase steps, no
/// frequency offset, captures of another size, plan or layout than the
/// first, residuals far above the noise).
inline calibration calibrate(std::span<const capture> sweep, image_view<const float> target_depth_m,
                             const calibrate_options& options = {}) {
    (void)sweep;
    (void)target_depth_m;
    (void)options;
    throw calibration_error("calibrate: not built yet");
}

} // namespace dtof
