// A user-defined sensor layout (row_interleaved.hpp: even rows heterodyne,
// odd rows homodyne, one exposure) used with no change to the library:
// register it, build a synthetic capture with the exact forward model,
// demultiplex it through the registry by the name in meta.layout, and run the
// same pixel kernel as for any other layout.
#include <cmath>
#include <cstdio>

#include <dtof/kernels/pixel_kernels.hpp>
#include <dtof/layout/layout.hpp>
#include <dtof/model/forward.hpp>

#include "row_interleaved.hpp"

int main() {
    constexpr auto plan = dtof::design<dtof::mhz(30), dtof::ms(1.5)>();
    constexpr double true_velocity = 12.5; // m/s, towards the camera
    dtof::layout_registry::global().add<row_interleaved>();

    dtof::capture_meta meta;
    meta.width = 32;
    meta.height = 16;
    meta.exposure_s = plan.exposure_s();
    meta.illumination_hz = plan.illumination_hz();
    meta.layout = "row_interleaved";
    meta.subframes = {{plan.heterodyne_hz(), 0.0, 0.0, 0, dtof::pixel_set::even, 0},
                      {plan.illumination_hz(), 0.0, 0.0, 0, dtof::pixel_set::odd, 0}};

    // The scene: a slanted surface 0.2 .. 0.8 m away, all of it moving at 12.5 m/s.
    const auto model = dtof::sinusoidal_model(plan, 2e7); // electrons per unit of the integral
    const dtof::any_layout layout = dtof::layout_of(meta);
    dtof::raw_planes raw{1, meta.height, meta.width,
                         std::vector<float>(std::size_t(meta.width) * meta.height)};
    for (int y = 0; y < meta.height; ++y)
        for (int x = 0; x < meta.width; ++x) {
            const int j = layout.subframe_at(meta, 0, x, y);
            const auto& s = meta.subframes[std::size_t(j)];
            const auto light =
                dtof::received_light::colocated(1.0, 0.2, 0.2 + 0.02 * x, true_velocity);
            raw.plane(0)[std::size_t(y) * meta.width + x] = static_cast<float>(model.difference(
                model.window(s.sensor_frequency_hz, s.phase_rad, s.start_s), light));
        }

    const auto frames = dtof::demultiplex_all(layout, meta, raw);
    dtof::image_buffer<float> velocity(meta.width, meta.height);
    dtof::image_buffer<std::uint8_t> reason(meta.width, meta.height);
    dtof::kernels::ratio_velocity<plan>(
        dtof::kernels::ratio_planes<float>{frames.subframes[0].view(), frames.subframes[1].view()},
        {velocity.view(), reason.view()});

    double sum = 0.0, worst = 0.0;
    int valid = 0;
    for (int y = 0; y < meta.height; ++y)
        for (int x = 0; x < meta.width; ++x)
            if (reason(x, y) == 0 && frames.valid(x, y)) {
                sum += velocity(x, y);
                worst = std::fmax(worst, std::fabs(velocity(x, y) - true_velocity));
                ++valid;
            }
    const double mean = sum / valid;
    std::printf("layout \"%s\": %d of %d pixels valid\n", std::string(layout.name()).c_str(), valid,
                meta.width * meta.height);
    std::printf("recovered v = %.3f m/s (true %.3f m/s), worst pixel off by %.2e m/s\n", mean,
                true_velocity, worst);
    return valid == meta.width * meta.height && worst < 1e-3 ? 0 : 1;
}
