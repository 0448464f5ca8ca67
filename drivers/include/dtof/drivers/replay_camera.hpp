#pragma once
// A camera that plays back the raw planes of a capture: each exposure gets
// the next plane measured by this camera's sensor (planes in order). Timing
// comes from the sequencer (the frame starts at the planned time); the
// capture's own start times are not replayed.
#include <filesystem>
#include <vector>

#include <dtof/core/capture.hpp>

#include "camera.hpp"

namespace dtof::drivers {

class replay_camera : public camera {
  public:
    /// Plays `cap` (moved in); `sensor` selects the planes of a dual-sensor
    /// capture; `source`, when given, is the folder it was read from (the
    /// caller reads it, e.g. with dtof::io::read_capture), named by describe().
    explicit replay_camera(capture cap, int sensor = 0, std::filesystem::path source = {});

    std::string describe() const override;
    int width() const override { return cap_.meta.width; }
    int height() const override { return cap_.meta.height; }
    /// The noise the replayed capture's meta.json records.
    sensor_noise noise() const override {
        const auto& m = cap_.meta;
        return {m.read_noise_e, m.adc_step_e, m.dark_current_e_per_s, m.full_well_e, m.noise_free};
    }
    int sensor() const override { return sensor_; }
    void open() override {}
    void set_exposure(double seconds) override;
    void start() override;
    void trigger(const exposure_request& request) override;
    frame read_frame(std::chrono::milliseconds timeout) override;
    void stop() override { started_ = false; }

    /// The planes this camera plays, in order.
    const std::vector<int>& planes() const { return planes_; }

  private:
    capture cap_;
    int sensor_;
    std::filesystem::path source_;
    std::vector<int> planes_;
    std::size_t next_ = 0;
    double exposure_s_ = 0.0;
    bool started_ = false;
    bool triggered_ = false;
    exposure_request pending_{};
};

} // namespace dtof::drivers
