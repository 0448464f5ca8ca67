#pragma once
// A camera whose frames are rendered on request: the renderer gets the
// subframes of the exposure (frequency, phase, start on the capture's time
// axis, pixel set, sensor), the exposure and the camera's sensor, and returns
// the plane that sensor records. sim_renderer.hpp connects it to the
// simulator (dtof/sim); any other callable works too.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <dtof/core/capture.hpp>
#include <dtof/core/view.hpp>

#include <dtof/drivers/camera.hpp>

namespace dtof::drivers {

/// One rendered plane: A - B and, optionally, A + B [electrons], each of the
/// camera's width x height.
struct rendered_plane {
    image_buffer<float> difference_e;
    image_buffer<float> intensity_e; ///< 0 x 0: none
};

/// Renders what sensor `sensor` records during one exposure of `exposure_s`
/// seconds in which the generator drives `subframes`.
using exposure_renderer = std::function<rendered_plane(std::span<const subframe> subframes,
                                                       double exposure_s, int sensor)>;

/// Renders one subframe over the whole plane.
using subframe_renderer = std::function<rendered_plane(const subframe& s, double exposure_s)>;

/// An exposure renderer from a per-subframe one: each subframe of the
/// exposure fills the pixels of the plane of width x height that the layout
/// (named as in meta.json, looked up in dtof::layout_registry::global())
/// gives it, those where its subframe_at() returns the subframe: all of them
/// (sequential, dual_sensor), the even or odd sites (checkerboard), a cell of
/// each 2x2 block (a mosaic). Throws camera_error for a layout that is not
/// registered.
exposure_renderer compose_subframes(subframe_renderer render, int width, int height,
                                    const std::string& layout);

/// The same for the checkerboard's pixel sets: all pixels, or the even / odd
/// sites, (x + y) % 2 == 0 being even.
exposure_renderer compose_subframes(subframe_renderer render, int width, int height);

class simulated_camera : public camera {
  public:
    simulated_camera(exposure_renderer render, int width, int height, int sensor = 0);

    std::string describe() const override;
    int width() const override { return width_; }
    int height() const override { return height_; }
    int sensor() const override { return sensor_; }
    sensor_noise noise() const override { return noise_; }
    /// The noise of the simulated sensor, for the capture's meta.json.
    void set_noise(const sensor_noise& n) { noise_ = n; }
    void open() override {}
    void set_exposure(double seconds) override;
    void start() override;
    void trigger(const exposure_request& request) override;
    frame read_frame(std::chrono::milliseconds timeout) override;
    void stop() override { started_ = false; }

  private:
    exposure_renderer render_;
    int width_, height_, sensor_;
    double exposure_s_ = 0.0;
    bool started_ = false;
    bool triggered_ = false;
    exposure_request pending_{};
    std::uint64_t sequence_ = 0;
    sensor_noise noise_{};
};

} // namespace dtof::drivers
