#include "dtof/drivers/simulated_camera.hpp"

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

exposure_renderer compose_subframes(subframe_renderer render, int width, int height) {
    return [render = std::move(render), width, height](std::span<const subframe> subframes,
                                                       double exposure_s, int sensor) {
        const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
        rendered_plane out;
        out.difference_e.assign(n, 0.0f);
        bool with_intensity = true;
        bool any = false;
        for (const auto& s : subframes) {
            if (s.sensor != sensor) continue;
            const rendered_plane one = render(s, exposure_s);
            if (one.difference_e.size() != n)
                throw camera_error(camera_error::kind::bad_frame,
                                   "simulated camera: the renderer returned " +
                                       std::to_string(one.difference_e.size()) + " values for a " +
                                       std::to_string(width) + " x " + std::to_string(height) +
                                       " plane");
            with_intensity = with_intensity && one.intensity_e.size() == n;
            if (with_intensity && out.intensity_e.empty()) out.intensity_e.assign(n, 0.0f);
            for (int y = 0; y < height; ++y)
                for (int x = 0; x < width; ++x) {
                    const bool even = (x + y) % 2 == 0;
                    if ((s.pixels == pixel_set::even && !even) ||
                        (s.pixels == pixel_set::odd && even))
                        continue;
                    const std::size_t i = static_cast<std::size_t>(y) * width + x;
                    out.difference_e[i] = one.difference_e[i];
                    if (with_intensity) out.intensity_e[i] = one.intensity_e[i];
                }
            any = true;
        }
        if (!with_intensity) out.intensity_e.clear();
        if (!any)
            throw camera_error(camera_error::kind::bad_frame,
                               "simulated camera: no subframe of this exposure is on sensor " +
                                   std::to_string(sensor));
        return out;
    };
}

simulated_camera::simulated_camera(exposure_renderer render, int width, int height, int sensor)
    : render_(std::move(render)), width_(width), height_(height), sensor_(sensor) {
    if (!render_)
        throw camera_error(camera_error::kind::bad_descriptor, "simulated camera: no renderer");
    if (width < 1 || height < 1)
        throw camera_error(camera_error::kind::bad_descriptor,
                           "simulated camera: width and height must be positive");
}

std::string simulated_camera::describe() const {
    return "simulated camera " + std::to_string(width_) + " x " + std::to_string(height_) +
           " (sensor " + std::to_string(sensor_) + ")";
}

void simulated_camera::set_exposure(double seconds) {
    if (!(seconds > 0))
        throw camera_error(camera_error::kind::bad_frame,
                           describe() + ": exposure must be positive");
    exposure_s_ = seconds;
}

void simulated_camera::start() {
    started_ = true;
    sequence_ = 0;
}

void simulated_camera::trigger(const exposure_request& request) {
    if (!started_)
        throw camera_error(camera_error::kind::not_started,
                           describe() + ": trigger before start()");
    pending_ = request;
    triggered_ = true;
}

frame simulated_camera::read_frame(std::chrono::milliseconds) {
    if (!started_ || !triggered_)
        throw camera_error(camera_error::kind::not_started,
                           describe() + ": read_frame without start() and trigger()");
    triggered_ = false;
    rendered_plane p = render_(pending_.subframes, exposure_s_, sensor_);
    const std::size_t n = static_cast<std::size_t>(width_) * height_;
    if (p.difference_e.size() != n || (!p.intensity_e.empty() && p.intensity_e.size() != n))
        throw camera_error(camera_error::kind::bad_frame,
                           describe() + ": the renderer returned " +
                               std::to_string(p.difference_e.size()) + " values, expected " +
                               std::to_string(n));
    frame f;
    f.width = width_;
    f.height = height_;
    f.difference_e = std::move(p.difference_e);
    f.intensity_e = std::move(p.intensity_e);
    f.exposure_s = exposure_s_;
    f.start_s = pending_.planned_start_s;
    f.sequence = sequence_++;
    return f;
}

} // namespace dtof::drivers
