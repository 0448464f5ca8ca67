// The calibration-folder reader: the input is calibration.json, beside the
// valid maps of a 3 x 2 paper calibration (degree 1).
#include <dtof/io/calibration.hpp>

#include "fuzz_support.hpp"

namespace {

const std::filesystem::path& folder() {
    static const std::filesystem::path dir = [] {
        const auto d = dtof_fuzz::scratch() / "calibration";
        dtof::calibration c;
        c.method = dtof::calibration_method::paper;
        c.plan.width = 3;
        c.plan.height = 2;
        c.plan.layout = "sequential";
        c.plan.illumination_hz = 30e6;
        c.plan.exposure_s = 1.5e-3;
        c.plan.subframes = {{30000666.666666668, 0.0, 0.0, 0}, {30e6, 0.0, 0.0, 1}};
        c.fixed_pattern_rad = dtof::image_buffer<float>(3, 2, 0.01f);
        c.residuals.rms_map = dtof::image_buffer<float>(3, 2, 2.0f);
        c.rig.exposure_s = 1.5e-3;
        c.paper.static_offsets = {{0, {0.1, 0.2}}};
        c.paper.phase_polynomial = dtof::plane_stack<float>(2, 2, 3, std::vector<float>(12, 1.0f));
        c.paper.doppler_gain = dtof::image_buffer<float>(3, 2, 1.0f);
        dtof::io::write_calibration(d, c);
        return d;
    }();
    return dir;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const auto& dir = folder();
    dtof_fuzz::put(dir / dtof::io::calibration_file, dtof_fuzz::as_text(data, size));
    try {
        const auto c = dtof::io::read_calibration(dir);
        // Whatever is accepted agrees with the maps on disk.
        if (c.fixed_pattern_rad.pixels.size() != 6 || c.plan.width * c.plan.height != 6)
            std::abort();
    } catch (const dtof::io_error&) {
    }
    return 0;
}
