#pragma once
// Simulated sequences (capture-format.md, "Sequences"): frame n is the same
// capture rendered n / fps later, every time of its meta (the subframes'
// start_s and reference_time_s) shifted by that much, so the scene has moved
// on and the truth is the scene at the frame's own reference time. The
// frames share one time axis, the simulation's: the sequence's start times
// are the shifts. Each frame has noise of its own, from a seed derived from
// the run's seed (frame 0 keeps the run's seed: it is the single capture).
// Needs dtof::io (the sequence and capture folders).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "../core/capture.hpp"
#include "../core/error.hpp"
#include "../io/sequence.hpp"
#include "render.hpp"
#include "write.hpp"

namespace dtof::sim {

/// `meta` with every time shifted by `dt` [s]: the same capture taken dt later.
inline capture_meta shifted_meta(capture_meta meta, double dt) {
    for (auto& s : meta.subframes)
        s.start_s += dt;
    meta.reference_time_s += dt;
    return meta;
}

/// The noise seed of frame `n` of a run seeded `seed`: `seed` itself for
/// frame 0, then splitmix64 of seed and n (seeds of neighbouring runs do not
/// repeat one another's frames, as seed + n would).
inline std::uint64_t frame_seed(std::uint64_t seed, std::size_t n) {
    if (n == 0) return seed;
    std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * (static_cast<std::uint64_t>(n) + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/// A simulated sequence: how many frames, at what rate.
struct sequence_request {
    std::size_t frames = 1;
    double frames_per_second = 30.0;
};

/// The sequence's frames and start times (n / fps) as sequence.json lists them.
inline io::sequence_info sequence_info_of(const sequence_request& r) {
    if (r.frames < 1) throw domain_error("sequence: the number of frames must be at least 1");
    if (!(r.frames_per_second > 0.0) || !std::isfinite(r.frames_per_second))
        throw domain_error("sequence: the frame rate must be a positive number of frames per "
                           "second, got " +
                           std::to_string(r.frames_per_second));
    io::sequence_info s = io::steady_sequence(r.frames, r.frames_per_second);
    s.clock = "simulation: frame n is the capture rendered n / frames_per_second later; its "
              "meta.json times are on the same axis";
    return s;
}

/// Frame `n` of the sequence: `meta` rendered n / fps later with frame_seed.
template <forward_layout Layout>
simulation render_sequence_frame(const scene& sc, const device& dev, const capture_meta& meta,
                                 const Layout& layout, const render_options& options,
                                 const sequence_request& r, std::size_t n) {
    render_options o = options;
    o.seed = frame_seed(options.seed, n);
    return render(sc, dev, shifted_meta(meta, static_cast<double>(n) / r.frames_per_second), layout,
                  o);
}

/// Renders every frame and writes the sequence folder `dir` atomically (each
/// frame a capture folder with its truth, as write_simulation writes it).
/// `extra(n)`, if given, returns meta.json keys for frame n (keep hidden
/// physics out of them); `on_frame(n)` is called before frame n is rendered.
template <forward_layout Layout>
void write_simulated_sequence(const std::filesystem::path& dir, const scene& sc, const device& dev,
                              const capture_meta& meta, const Layout& layout,
                              const render_options& options, const sequence_request& r,
                              bool overwrite = false,
                              const std::function<nlohmann::json(std::size_t)>& extra = {},
                              const std::function<void(std::size_t)>& on_frame = {}) {
    const io::sequence_info info = sequence_info_of(r);
    io::write_sequence(
        dir, info,
        [&](std::size_t n, const std::filesystem::path& folder) {
            if (on_frame) on_frame(n);
            const simulation s = render_sequence_frame(sc, dev, meta, layout, options, r, n);
            write_simulation(folder, s, dev, false, extra ? extra(n) : nlohmann::json::object());
        },
        overwrite);
}

} // namespace dtof::sim
