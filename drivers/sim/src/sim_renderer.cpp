#include "dtof/drivers/sim_renderer.hpp"

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <utility>

#include <dtof/layout/registry.hpp>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

exposure_renderer simulator_renderer(simulator_setup setup) {
    any_layout layout = [&] {
        try {
            return layout_registry::global().make(setup.layout);
        } catch (const layout_error& e) {
            throw camera_error(camera_error::kind::bad_descriptor,
                               std::string("simulator renderer: ") + e.what());
        }
    }();
    auto state = std::make_shared<std::pair<simulator_setup, std::uint64_t>>(std::move(setup), 0);
    return [state, layout = std::move(layout)](std::span<const subframe> subframes,
                                               double exposure_s, int sensor) {
        const simulator_setup& s = state->first;
        capture_meta meta;
        meta.width = s.device.camera.width;
        meta.height = s.device.camera.height;
        meta.exposure_s = exposure_s;
        meta.illumination_hz = s.illumination_hz;
        meta.illumination_harmonics = s.illumination_harmonics;
        meta.sensor_harmonics = s.sensor_harmonics;
        meta.layout = s.layout;
        // The exposure's subframes alone, their planes numbered from 0.
        std::map<int, int> renumber;
        for (const auto& sf : subframes)
            renumber.emplace(sf.plane, static_cast<int>(renumber.size()));
        int wanted = -1;
        for (auto sf : subframes) {
            sf.plane = renumber[sf.plane];
            if (sf.sensor == sensor && wanted < 0) wanted = sf.plane;
            meta.subframes.push_back(sf);
        }
        if (wanted < 0)
            throw camera_error(camera_error::kind::bad_frame,
                               "simulator renderer: no subframe of this exposure is on sensor " +
                                   std::to_string(sensor));
        meta.reference_time_s = meta.subframes.front().start_s;
        // a subframe on a second sensor needs the map from its pixels to sensor 0's
        for (const auto& sf : meta.subframes)
            if (sf.sensor > 0) meta.registration = s.registration.value_or(affine2{});
        sim::render_options opt = s.options;
        opt.seed = s.options.seed + state->second++;
        opt.progress = {};
        const sim::simulation out = sim::render(s.scene, s.device, meta, layout, opt);
        const std::size_t n = static_cast<std::size_t>(meta.width) * meta.height;
        rendered_plane p;
        p.difference_e = image_buffer<float>(meta.width, meta.height);
        const float* d = out.cap.raw.plane(wanted);
        std::copy(d, d + n, p.difference_e.pixels.begin());
        if (!out.cap.intensity.pixels.empty()) {
            p.intensity_e = image_buffer<float>(meta.width, meta.height);
            const float* i = out.cap.intensity.plane(wanted);
            std::copy(i, i + n, p.intensity_e.pixels.begin());
        }
        return p;
    };
}

} // namespace dtof::drivers
