#include "dtof/drivers/replay_camera.hpp"

#include <algorithm>
#include <set>

#include "dtof/drivers/errors.hpp"

#if DTOF_DRIVERS_HAVE_IO
#include <dtof/io/capture.hpp>
#endif

namespace dtof::drivers {

replay_camera::replay_camera(capture cap, int sensor) : cap_(std::move(cap)), sensor_(sensor) {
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

replay_camera replay_camera::from_folder(const std::filesystem::path& dir, int sensor) {
#if DTOF_DRIVERS_HAVE_IO
    replay_camera c(dtof::io::read_capture(dir), sensor);
    c.source_ = dir;
    return c;
#else
    (void)sensor;
    throw driver_error("replay camera: " + dir.string() +
                       ": this build of dtof::drivers has no capture reader (dtof::io)");
#endif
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
    f.width = cap_.meta.width;
    f.height = cap_.meta.height;
    f.difference_e.assign(cap_.raw.plane(p), cap_.raw.plane(p) + n);
    if (!cap_.intensity.pixels.empty() && p < cap_.intensity.planes)
        f.intensity_e.assign(cap_.intensity.plane(p), cap_.intensity.plane(p) + n);
    f.exposure_s = exposure_s_;
    f.start_s = pending_.planned_start_s;
    f.sequence = next_;
    ++next_;
    return f;
}

} // namespace dtof::drivers
