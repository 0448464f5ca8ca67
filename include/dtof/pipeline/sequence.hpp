#pragma once
// A sequence of captures (a video) reconstructed frame by frame with the same
// options. The result keeps every frame's reconstruction with its start time
// and the frame rate: what a stage working across frames (temporal
// denoising, tracking) needs, run after this one on sequence_reconstruction.
// The frames are fetched one at a time, so only one capture is held at once.
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "../core/capture.hpp"
#include "../core/error.hpp"
#include "options.hpp"
#include "reconstruct.hpp"
#include "reconstruction.hpp"

namespace dtof {

/// Every frame's reconstruction, in frame order, with when each frame started [s].
struct sequence_reconstruction {
    std::vector<reconstruction> frames;
    std::vector<double> start_s;
    double frames_per_second = 0.0;

    std::size_t size() const { return frames.size(); }
};

namespace detail {

/// The loop of reconstruct_sequence; `get(i)` returns capture i by value or
/// by reference (captures in memory are not copied).
template <class Get>
sequence_reconstruction
reconstruct_frames(std::size_t count, const Get& get, std::span<const double> start_s,
                   double frames_per_second, const reconstruct_options& options) {
    if (count == 0) throw domain_error("reconstruct_sequence: a sequence needs frames");
    if (start_s.size() != count)
        throw domain_error("reconstruct_sequence: " + std::to_string(start_s.size()) +
                           " start times for " + std::to_string(count) + " frames");
    for (std::size_t i = 1; i < count; ++i)
        if (!(start_s[i] > start_s[i - 1]))
            throw domain_error("reconstruct_sequence: frame " + std::to_string(i) +
                               " does not start after frame " + std::to_string(i - 1));
    if (!(frames_per_second > 0.0))
        throw domain_error("reconstruct_sequence: the frame rate must be positive");
    sequence_reconstruction out;
    out.start_s.assign(start_s.begin(), start_s.end());
    out.frames_per_second = frames_per_second;
    out.frames.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        reconstruct_options o = options;
        if (options.progress)
            o.progress = [&, i](double f) {
                options.progress((static_cast<double>(i) + f) / static_cast<double>(count));
            };
        out.frames.push_back(reconstruct(get(i), o));
    }
    if (options.progress) options.progress(1.0);
    return out;
}

} // namespace detail

/// Reconstructs frames 0 .. count - 1, `frame(i)` giving capture i, each with
/// `options`; options.progress, if set, sees the fraction of the whole
/// sequence. `start_s` holds one start time per frame, increasing.
inline sequence_reconstruction
reconstruct_sequence(std::size_t count, const std::function<capture(std::size_t)>& frame,
                     std::span<const double> start_s, double frames_per_second,
                     const reconstruct_options& options = {}) {
    return detail::reconstruct_frames(count, frame, start_s, frames_per_second, options);
}

/// The same for captures in memory.
inline sequence_reconstruction reconstruct_sequence(std::span<const capture> frames,
                                                    std::span<const double> start_s,
                                                    double frames_per_second,
                                                    const reconstruct_options& options = {}) {
    return detail::reconstruct_frames(
        frames.size(), [&](std::size_t i) -> const capture& { return frames[i]; }, start_s,
        frames_per_second, options);
}

} // namespace dtof
