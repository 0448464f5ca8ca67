#pragma once
// One interface for every camera backend: open, set the exposure, start,
// trigger an exposure, read its frame with a timeout, stop. A frame carries
// the bucket difference A - B per pixel [electrons], optionally A + B, its
// exposure and its start time relative to the phase origin set by the
// generator's phase sync just before this exposure (the sequencer places
// that on the capture's common time axis, capture_sequencer.hpp).
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <dtof/core/capture.hpp>
#include <dtof/core/view.hpp>

namespace dtof::drivers {

struct frame {
    image_buffer<float> difference_e; ///< A - B [electrons]; its size is the frame's
    image_buffer<float> intensity_e;  ///< A + B [electrons]; 0 x 0 when the camera has none
    double exposure_s = 0.0;          ///< T [s]
    double start_s = 0.0;             ///< exposure start after this exposure's phase sync [s]
    std::uint64_t sequence = 0;       ///< frames delivered since start()

    int width() const { return difference_e.width; }
    int height() const { return difference_e.height; }
    bool has_intensity() const { return !intensity_e.pixels.empty(); }
};

/// What a camera knows of its sensor's noise, written into the capture's
/// meta.json (capture-format.md, "Noise"); an absent value is unknown, never 0.
struct sensor_noise {
    std::optional<double> read_noise_e;         ///< per bucket, standard deviation [electrons]
    std::optional<double> adc_step_e;           ///< electrons per ADC code
    std::optional<double> dark_current_e_per_s; ///< per bucket [electrons per second]
    std::optional<double> full_well_e;          ///< bucket capacity [electrons]
    bool noise_free = false;                    ///< frames are exact expectations (simulation)
};

/// What the generator drives during one exposure, and when it should start.
struct exposure_request {
    /// The subframes this exposure measures (one, or two sharing a plane or
    /// exposed on two sensors at once), with start_s on the capture's common
    /// time axis (what a renderer evaluates the scene at).
    std::vector<subframe> subframes;
    /// Planned start after this exposure's phase sync [s].
    double planned_start_s = 0.0;
    /// The host clock's reading at that phase sync.
    std::chrono::steady_clock::time_point phase_origin{};
    /// Index of this exposure in the capture (0, 1, ...).
    int index = 0;
};

class camera {
  public:
    virtual ~camera() = default;
    virtual std::string describe() const = 0;
    virtual int width() const = 0;
    virtual int height() const = 0;
    /// Which sensor of a dual-sensor rig this camera is (0 or 1).
    virtual int sensor() const { return 0; }
    /// The sensor's noise as far as the camera knows it (nothing by default).
    virtual sensor_noise noise() const { return {}; }
    virtual void open() = 0;
    virtual void set_exposure(double seconds) = 0;
    virtual void start() = 0;
    /// Starts (or, for a free-running camera, marks) one exposure.
    virtual void trigger(const exposure_request& request) = 0;
    /// The frame of the last triggered exposure; throws timeout_error when it
    /// does not arrive within `timeout`.
    virtual frame read_frame(std::chrono::milliseconds timeout) = 0;
    virtual void stop() = 0;
};

} // namespace dtof::drivers
