#include "dtof/drivers/simulated_camera.hpp"

#include <string>
#include <utility>

#include <dtof/layout/registry.hpp>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

namespace {

bool fits(const image_buffer<float>& b, int width, int height) {
    return b.width == width && b.height == height &&
           b.pixels.size() == static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
}

std::string size_of(const image_buffer<float>& b) {
    return std::to_string(b.width) + " x " + std::to_string(b.height) + " (" +
           std::to_string(b.pixels.size()) + " values)";
}

} // namespace

exposure_renderer compose_subframes(subframe_renderer render, int width, int height,
                                    const std::string& layout) {
    any_layout placed = [&] {
        try {
            return layout_registry::global().make(layout);
        } catch (const layout_error& e) {
            throw camera_error(camera_error::kind::bad_descriptor,
                               std::string("simulated camera: ") + e.what());
        }
    }();
    return [render = std::move(render), width, height, layout, placed = std::move(placed)](
               std::span<const subframe> subframes, double exposure_s, int sensor) {
        // The exposure's subframes as a capture of the layout: its
        // subframe_at() says which samples each subframe's reference drives.
        capture_meta m;
        m.width = width;
        m.height = height;
        m.exposure_s = exposure_s;
        m.layout = layout;
        m.subframes.assign(subframes.begin(), subframes.end());
        rendered_plane out;
        out.difference_e = image_buffer<float>(width, height);
        bool with_intensity = true;
        bool any = false;
        for (std::size_t j = 0; j < subframes.size(); ++j) {
            const auto& s = subframes[j];
            if (s.sensor != sensor) continue;
            const rendered_plane one = render(s, exposure_s);
            if (!fits(one.difference_e, width, height))
                throw camera_error(camera_error::kind::bad_frame,
                                   "simulated camera: the renderer returned " +
                                       size_of(one.difference_e) + " for a " +
                                       std::to_string(width) + " x " + std::to_string(height) +
                                       " plane");
            with_intensity = with_intensity && fits(one.intensity_e, width, height);
            if (with_intensity && out.intensity_e.pixels.empty())
                out.intensity_e = image_buffer<float>(width, height);
            for (int y = 0; y < height; ++y)
                for (int x = 0; x < width; ++x) {
                    if (placed.subframe_at(m, s.plane, x, y) != static_cast<int>(j)) continue;
                    out.difference_e(x, y) = one.difference_e(x, y);
                    if (with_intensity) out.intensity_e(x, y) = one.intensity_e(x, y);
                }
            any = true;
        }
        if (!with_intensity) out.intensity_e = {};
        if (!any)
            throw camera_error(camera_error::kind::bad_frame,
                               "simulated camera: no subframe of this exposure is on sensor " +
                                   std::to_string(sensor));
        return out;
    };
}

exposure_renderer compose_subframes(subframe_renderer render, int width, int height) {
    return compose_subframes(std::move(render), width, height, std::string(checkerboard::name));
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
    if (!fits(p.difference_e, width_, height_) ||
        (!p.intensity_e.pixels.empty() && !fits(p.intensity_e, width_, height_)))
        throw camera_error(camera_error::kind::bad_frame,
                           describe() + ": the renderer returned " + size_of(p.difference_e) +
                               (p.intensity_e.pixels.empty()
                                    ? std::string()
                                    : " and an intensity plane of " + size_of(p.intensity_e)) +
                               ", expected " + std::to_string(width_) + " x " +
                               std::to_string(height_));
    frame f;
    f.difference_e = std::move(p.difference_e);
    f.intensity_e = std::move(p.intensity_e);
    f.exposure_s = exposure_s_;
    f.start_s = pending_.planned_start_s;
    f.sequence = sequence_++;
    return f;
}

} // namespace dtof::drivers
