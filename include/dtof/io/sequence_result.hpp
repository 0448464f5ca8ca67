#pragma once
// A reconstructed sequence as a folder (capture-format.md, "Sequences"): one
// result folder per frame (frame_0000/, ... as write_reconstruction writes
// them), velocity.png, an animated PNG (animation.hpp) of the velocity maps
// at the sequence's frame rate with one colour range for every frame, and
// sequence_result.json listing the frames, their start times, the rate and
// that range. Written atomically, as a whole. Needs dtof::io and pulls in
// dtof/pipeline.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../pipeline/sequence.hpp"
#include "animation.hpp"
#include "atomic_folder.hpp"
#include "colormap.hpp"
#include "error.hpp"
#include "file.hpp"
#include "png.hpp"
#include "reconstruction.hpp"
#include "sequence.hpp"

namespace dtof::io {

inline constexpr const char* sequence_result_file = "sequence_result.json";
inline constexpr const char* velocity_animation_file = "velocity.png";

/// How a reconstructed sequence is written.
struct sequence_result_options {
    /// The animation's velocity range; unset: auto_range (symmetric about
    /// zero) over the valid pixels of every frame.
    std::optional<display_range> velocity_range;
    double clip_percent = 1.0;
    int scale = 0; ///< integer upscaling of the animation; 0 picks one
    bool overwrite = true;
};

/// The animation's frames: every frame's velocity map with its colour bar,
/// drawn with `range`.
inline std::vector<rgb_image> velocity_frames(const sequence_reconstruction& s,
                                              const display_range& range, int scale = 0) {
    if (s.frames.empty()) throw io_error("animation: the sequence has no frames");
    std::vector<std::span<const float>> maps;
    for (const auto& f : s.frames)
        maps.push_back(f.velocity_mps.pixels);
    return render_map_frames(maps, s.frames[0].width(), s.frames[0].height(),
                             {colormap::diverging_blue_red, range, "velocity [m/s]", scale});
}

/// The velocity range of the animation: the user's, or one from all frames' data.
inline display_range sequence_velocity_range(const sequence_reconstruction& s,
                                             const sequence_result_options& o) {
    if (o.velocity_range) return *o.velocity_range;
    std::vector<std::span<const float>> maps;
    for (const auto& f : s.frames)
        maps.push_back(f.velocity_mps.pixels);
    return common_range(maps, range_kind::symmetric, o.clip_percent);
}

/// Writes the folder described above; `info(i)` is frame i's result.json
/// (describe(r, ...) and whatever the caller adds). Returns the velocity
/// range the animation was drawn with.
inline display_range
write_sequence_reconstruction(const std::filesystem::path& dir, const sequence_reconstruction& s,
                              const std::function<nlohmann::json(std::size_t)>& info,
                              const sequence_result_options& o = {}) {
    if (s.frames.empty() || s.start_s.size() != s.frames.size())
        throw io_error(dir.string() + ": " + std::to_string(s.frames.size()) +
                       " reconstructions with " + std::to_string(s.start_s.size()) +
                       " start times");
    for (const auto& f : s.frames)
        if (f.width() != s.frames[0].width() || f.height() != s.frames[0].height())
            throw io_error(dir.string() + ": the frames' reconstructions differ in size");
    const display_range range = sequence_velocity_range(s, o);
    const std::vector<rgb_image> frames = velocity_frames(s, range, o.scale);
    nlohmann::json doc;
    doc["format"] = "dtof-result-sequence";
    doc["version"] = 1;
    doc["frame_count"] = s.frames.size();
    doc["frames_per_second"] = s.frames_per_second;
    doc["animation"] = {{"file", velocity_animation_file},
                        {"map", "velocity_mps"},
                        {"velocity_range_mps", {range.lo, range.hi}},
                        {"range_from", o.velocity_range ? "the user" : "every frame's data"}};
    doc["frames"] = nlohmann::json::array();
    for (std::size_t i = 0; i < s.frames.size(); ++i)
        doc["frames"].push_back(
            {{"folder", frame_folder_name(i, s.frames.size())}, {"start_s", s.start_s[i]}});
    const std::string text = detail::dump_json(doc, (dir / sequence_result_file).string());
    // Every frame's pictures in the animation's velocity range, so that the
    // frames compare by colour.
    result_images frame_images;
    frame_images.velocity_range = range;
    write_folder_atomically(dir,
                            [&](const std::filesystem::path& staging) {
                                for (std::size_t i = 0; i < s.frames.size(); ++i)
                                    write_reconstruction(
                                        staging / frame_folder_name(i, s.frames.size()),
                                        s.frames[i], info ? info(i) : nlohmann::json::object(),
                                        frame_images, false);
                                write_file(staging / velocity_animation_file,
                                           {encode_apng(frames, s.frames_per_second)});
                                write_file(staging / sequence_result_file, {text});
                            },
                            {o.overwrite, sequence_result_file, "sequence result"});
    return range;
}

} // namespace dtof::io
