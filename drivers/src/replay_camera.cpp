#include "dtof/drivers/replay_camera.hpp"

#include <algorithm>
#include <set>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

replay_camera::replay_camera(capture cap, int sensor, std::filesystem::path source)
    : cap_(std::move(cap)), sensor_(sensor), source_(std::move(source)) {
    std::set<int> planes;
    for (const auto& s : cap_.meta.subframes)
        if (s.sensor == sensor_) planes.insert(s.plane);
    planes_.assign(planes.begin(), planes.end());
    const std::size_t plane_size = static_cast<std::size_t>(cap_.meta.width) * cap_.meta.height;
    if (cap_.raw.width != cap_.meta.width || cap_.raw.height != cap_.meta.height ||
        cap_.raw.pixels.size() != plane_size * static_cast<std::size_t>(cap_.raw.planes))
        throw camera_error(camera_error::kind::bad_frame,
                           "replay camera: the raw planes do not match the capture's size");
    for (int p : planes_)
        if (p < 0 || p >= cap_.raw.planes)
            throw camera_error(camera_error::kind::bad_frame, "replay camera: plane " +
                                                                  std::to_string(p) +
                                                                  " is outside the raw data");
    if (planes_.empty())
        throw camera_error(camera_error::kind::end_of_stream,
                           "replay camera: the capture has no plane measured by sensor " +
                               std::to_string(sensor_));
}

std::string replay_camera::describe() const {
    return "replay of " +
           (source_.empty() ? std::string("a capture in memory") : source_.string()) + " (sensor " +
           std::to_string(sensor_) + ", " + std::to_string(planes_.size()) + " planes)";
}

void replay_camera::set_exposure(double seconds) {
    exposure_s_ = seconds;
    if (cap_.meta.exposure_s > 0 &&
        std::abs(seconds - cap_.meta.exposure_s) > 1e-12 + 1e-9 * seconds)
        throw camera_error(camera_error::kind::bad_frame,
                           describe() + ": the recorded exposure is " +
                               std::to_string(cap_.meta.exposure_s) + " s, not the requested " +
                               std::to_string(seconds) + " s");
}

void replay_camera::start() {
    started_ = true;
    next_ = 0;
}

void replay_camera::trigger(const exposure_request& request) {
    if (!started_)
        throw camera_error(camera_error::kind::not_started,
                           describe() + ": trigger before start()");
    pending_ = request;
    triggered_ = true;
}

frame replay_camera::read_frame(std::chrono::milliseconds) {
    if (!started_ || !triggered_)
        throw camera_error(camera_error::kind::not_started,
                           describe() + ": read_frame without start() and trigger()");
    triggered_ = false;
    if (next_ >= planes_.size())
        throw camera_error(camera_error::kind::end_of_stream,
                           describe() + ": all " + std::to_string(planes_.size()) +
                               " planes were played; the capture asks for more exposures than "
                               "the replayed one holds");
    const int p = planes_[next_];
    const std::size_t n = static_cast<std::size_t>(cap_.meta.width) * cap_.meta.height;
    frame f;
    f.difference_e = image_buffer<float>(cap_.meta.width, cap_.meta.height);
    std::copy(cap_.raw.plane(p), cap_.raw.plane(p) + n, f.difference_e.pixels.begin());
    if (!cap_.intensity.pixels.empty() && p < cap_.intensity.planes) {
        f.intensity_e = image_buffer<float>(cap_.meta.width, cap_.meta.height);
        std::copy(cap_.intensity.plane(p), cap_.intensity.plane(p) + n,
                  f.intensity_e.pixels.begin());
    }
    f.exposure_s = exposure_s_;
    f.start_s = pending_.planned_start_s;
    f.sequence = next_;
    ++next_;
    return f;
}

} // namespace dtof::drivers
