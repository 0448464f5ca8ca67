// A user's program: write a small noisy capture with the simulator (standing in
// for a camera), then the ten lines that reconstruct a capture folder.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "dtof/io/capture.hpp"
#include "dtof/io/reconstruction.hpp"
#include "dtof/pipeline/pipeline.hpp"
#include "dtof/sim/sim.hpp"

int main() {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / "dtof_pipeline_consumer";
    fs::remove_all(dir);
    std::vector<float> truth_depth;
    {
        auto p = dtof::sim::pmd19k();
        p.camera.width = 48;
        p.camera.height = 36;
        p.sensor.adc_bits = 16;
        dtof::sim::set_full_well(p.sensor, 4e7);
        dtof::sim::set_light_electrons(p.light, p.sensor, 2e7, p.exposure_s);
        dtof::sim::meta_request req;
        req.plan = dtof::make_plan(p.frequency_hz, p.exposure_s);
        req.subframes = dtof::sim::plan_kind::quadrature;
        req.width = 48;
        req.height = 36;
        dtof::sim::scene sc;
        sc.add("wall", dtof::sim::wall_at(1.5));
        dtof::sim::render_options o;
        o.intensity = false; // A - B only, as most cameras deliver
        const auto s = dtof::sim::render(sc, {p.camera, p.sensor, p.light},
                                         dtof::sim::make_meta(req), dtof::sequential{}, o);
        dtof::io::write_capture(dir / "capture", s.cap);
        truth_depth = s.truth.depth_m.pixels;
    }

    // ---- the user code: a capture folder in, a result folder out ----
    const dtof::capture cap = dtof::io::read_capture(dir / "capture");
    dtof::reconstruct_options options;
    options.max_speed_mps = 150.0;
    const dtof::reconstruction r = dtof::reconstruct(cap, options);
    dtof::io::write_reconstruction(dir / "result", r, dtof::io::describe(r, options));
    // ------------------------------------------------------------------

    const auto back = dtof::io::read_result(dir / "result");
    double error = 0; // mean depth error against the truth [m]
    std::size_t n = 0;
    for (std::size_t i = 0; i < r.pixels(); ++i)
        if (r.reason[i] == dtof::pixel_reason::ok) {
            error += back.maps.depth_m[i] - truth_depth[i];
            ++n;
        }
    error /= static_cast<double>(n ? n : 1);
    const bool ok = n > r.pixels() / 2 && std::fabs(error) < 0.01 &&
                    r.noise.source == dtof::noise_source::estimated &&
                    fs::exists(dir / "result" / "reason.npy") &&
                    fs::exists(dir / "result" / "velocity_sigma.npy");
    std::printf("pipeline consumer: %zu of %zu valid, mean depth error %.4f m, noise %s: %s\n", n,
                r.pixels(), error, dtof::to_string(r.noise.source), ok ? "ok" : "FAILED");
    fs::remove_all(dir);
    return ok ? 0 : 1;
}
