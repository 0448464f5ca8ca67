#pragma once
// The subcommands of the dtof tool. Each returns the process exit status:
// 0 success, 1 bad data (a capture that cannot be read or used, an output
// that cannot be written), 2 bad usage (thrown as usage_error).
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "dtof/core/error.hpp"

namespace dtof::tool {

/// The dtof tool: parses argv, runs one command, returns its exit status.
/// The layouts in dtof::layout_registry::global() at the call are the ones
/// the tool knows (its --layout choices, the captures it reads).
int run(int argc, char** argv);

/// A command line that asks for something impossible (exit status 2).
class usage_error : public error {
  public:
    using error::error;
};

struct design_args {
    double frequency_hz = 0.0;
    double exposure_s = 0.0;
    std::int64_t offset = 1;
    double electrons = 1e5;
    double contrast = 1.0;
    bool json = false;
};
int run_design(const design_args& a, std::ostream& out);

/// The rig's hidden physics as the user chose it; unset values come from the preset.
struct rig_args {
    std::string rig = "ideal";               ///< ideal | square_ish
    std::optional<double> fixed_pattern_rad; ///< max |delta_p| [rad]
    std::optional<double> gain_spread;       ///< gain 1 + uniform in [-spread, spread]
    double exposure_error = 0.0;             ///< the real exposure is T (1 + eps)
    std::optional<std::uint64_t> rig_seed;   ///< fixed pattern seed; the gain's is seed + 1
};

/// The flat target of the scenes "wall" and "plane".
struct target_args {
    std::optional<double> distance_m;
    std::optional<double> speed_mps;
};

/// The sensor layouts registered in dtof::layout_registry::global() now (the
/// built-in ones and any the program added): the choices of --layout.
std::vector<std::string> layout_names();

struct simulate_args {
    std::string scene;
    std::string preset;
    std::string plan = "three";
    std::string layout = "sequential";
    bool noise = true;
    std::uint64_t seed = 1;
    std::string out;
    int supersampling = 2;
    std::optional<double> spacing_s;
    bool simultaneous = false;
    rig_args rig;       ///< the hidden physics (--rig, --fixed-pattern, ...)
    target_args target; ///< --target-distance, --target-speed
    std::string sweep;  ///< --sweep SPEC; empty: one capture
    std::string waveform = "sine";
    std::optional<double> frequency_hz;
    std::optional<double> exposure_s;
    bool overwrite = false;
    bool intensity = true;
    std::optional<double> light_electrons; ///< A + B per exposure from white at 1 m
    bool no_falloff = false; ///< every surface lit as if 1 m from the source (no 1 / d^2)
    std::optional<double> full_well_e;
    std::optional<int> adc_bits;
    std::size_t frames = 0;        ///< --frames N: a sequence folder of N frames; 0: one capture
    double frames_per_second = 30; ///< --fps: frame n is rendered n / fps later
};
int run_simulate(const simulate_args& a, std::ostream& out, std::ostream& err);

struct reconstruct_args {
    std::string capture;
    std::string out;
    std::string estimator = "auto";
    double min_snr = 3.0;
    double max_speed_mps = 150.0;
    int threads = 0;
    bool quiet = false;
    bool reference_fit = false; ///< the model fit through pixel_fitter, not its tables
    bool align = false;         ///< warp the subframes onto the reference subframe first
    bool denoise = false;       ///< denoise the velocity map afterwards
    std::string denoiser;       ///< pooled or nlm; empty: pooled for the closed forms
    std::string calibration;    ///< a calibration folder to apply; empty: none
    std::string velocity_range; ///< "M" or "LO,HI" [m/s] (a sequence's too); empty: from the data
    std::string depth_range;    ///< "LO,HI" [m]; empty: from the data
};
int run_reconstruct(const reconstruct_args& a, std::ostream& out, std::ostream& err);

struct calibrate_args {
    std::vector<std::string> captures; ///< the sweep, one capture folder a step
    std::optional<double> target_depth_m;
    std::string target_depth_map; ///< float32 [height, width] .npy [m]
    std::string out;
    std::string method = "rig_model";
    int harmonics = 5;
    int polynomial_degree = 5;
    bool overwrite = false;
};
int run_calibrate(const calibrate_args& a, std::ostream& out, std::ostream& err);

int run_info(const std::string& capture, std::ostream& out, std::ostream& err);

/// dtof compare-layouts: one scene through several layouts (dtof/sim/layout_comparison.hpp).
struct compare_args {
    std::string scene = "slanted_edge";
    std::string preset = "mini";
    std::string plan = "three";
    std::string layouts = "sequential,checkerboard,dual_sensor"; ///< comma-separated
    std::optional<double>
        photons; ///< per pixel per exposure from white at 1 m; unset: the preset's
    std::optional<double> full_well_e;
    std::optional<double> exposure_s;
    std::optional<double> frequency_hz;
    std::optional<double> spacing_s;
    bool no_falloff = false;
    std::uint64_t seed = 1;
    int supersampling = 2;
    std::string estimator = "auto";
    double max_speed_mps = 150.0;
    double min_snr = 3.0;
    int threads = 0;
    std::string out;
};
int run_compare(const compare_args& a, std::ostream& out, std::ostream& err);

/// A message on one line: line breaks become "; ".
inline std::string one_line(std::string s) {
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '\r') continue;
        if (s[i] == '\n') {
            while (!out.empty() && out.back() == ' ')
                out.pop_back();
            if (i + 1 < s.size()) out += "; ";
            continue;
        }
        out += s[i];
    }
    return out;
}

} // namespace dtof::tool
