#pragma once
// The sequence folder (capture-format.md, "Sequences"): sequence.json and one
// ordinary capture folder per frame (frame_0000/, frame_0001/, ...), each a
// valid capture on its own. Reading checks the whole folder: the document,
// every frame folder (check_capture), and that every frame has the first
// frame's size, layout and plan, so that a reader of frame 0 knows them all.
// Writing stages the frames and sequence.json, checks the staged folder as
// a reader would, and only then moves it into place (atomic_folder.hpp): a
// failure never leaves a half sequence, nor touches a good one already there.
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../core/capture.hpp"
#include "atomic_folder.hpp"
#include "capture.hpp"
#include "error.hpp"
#include "file.hpp"
#include "meta_json.hpp"

namespace dtof::io {

inline constexpr const char* sequence_file = "sequence.json";
inline constexpr const char* sequence_format = "dtof-sequence";
inline constexpr int sequence_version = 1;

/// One frame of a sequence: its capture folder (relative to the sequence
/// folder) and when it started on the sequence's clock [s].
struct sequence_frame {
    std::string folder;
    double start_s = 0.0;
};

/// What sequence.json says.
struct sequence_info {
    double frames_per_second = 0.0;
    std::vector<sequence_frame> frames;
    /// Where the start times come from, for people ("simulation", "host clock").
    std::string clock;

    std::size_t size() const { return frames.size(); }
};

/// The folder name of frame `index`: frame_0000, frame_0001, ... (more digits
/// beyond 10000 frames, so that the names sort in frame order).
inline std::string frame_folder_name(std::size_t index, std::size_t count) {
    std::size_t digits = 4;
    for (std::size_t c = 10000; c < count; c *= 10)
        ++digits;
    const std::string n = std::to_string(index);
    return "frame_" + std::string(digits > n.size() ? digits - n.size() : 0, '0') + n;
}

/// The frames of a sequence recorded at a steady rate: frame n starts at
/// first_start_s + n / frames_per_second, in folders frame_NNNN.
inline sequence_info steady_sequence(std::size_t count, double frames_per_second,
                                     double first_start_s = 0.0) {
    sequence_info s;
    s.frames_per_second = frames_per_second;
    for (std::size_t n = 0; n < count; ++n)
        s.frames.push_back({frame_folder_name(n, count),
                            first_start_s + static_cast<double>(n) / frames_per_second});
    return s;
}

/// Whether `dir` is a sequence folder (has sequence.json).
inline bool is_sequence(const std::filesystem::path& dir) {
    std::error_code ec;
    return std::filesystem::is_regular_file(dir / sequence_file, ec);
}

namespace detail {

inline std::string sequence_source(const std::filesystem::path& dir) {
    return (dir / sequence_file).string();
}

/// Checks sequence.json's own rules (not the frame folders); the problems go
/// to `p`, prefixed with the file's path.
inline sequence_info parse_sequence(const nlohmann::json& doc, problem_list& p) {
    sequence_info s;
    if (!doc.is_object()) {
        p.add("", std::string("must be a JSON object, got ") + json_kind(doc));
        return s;
    }
    const auto format = doc.find("format");
    if (format == doc.end() || !format->is_string() || *format != sequence_format)
        p.add("format", std::string("must be \"") + sequence_format + "\"" +
                            (format == doc.end() ? " (it is missing)" : ", got " + brief(*format)));
    const auto version = doc.find("version");
    if (version == doc.end() || !version->is_number_integer() ||
        version->get<long long>() != sequence_version)
        p.add("version",
              "must be " + std::to_string(sequence_version) +
                  (version == doc.end() ? " (it is missing)" : ", got " + brief(*version)));
    const auto fps = doc.find("frames_per_second");
    if (fps == doc.end() || !fps->is_number() || !(fps->get<double>() > 0.0) ||
        !std::isfinite(fps->get<double>()))
        p.add("frames_per_second",
              "must be a positive number of frames per second" +
                  (fps == doc.end() ? std::string(" (it is missing)") : ", got " + brief(*fps)));
    else
        s.frames_per_second = fps->get<double>();
    if (const auto clock = doc.find("clock"); clock != doc.end()) {
        if (clock->is_string())
            s.clock = clock->get<std::string>();
        else
            p.add("clock", std::string("must be a string, got ") + json_kind(*clock));
    }
    const auto frames = doc.find("frames");
    if (frames == doc.end() || !frames->is_array() || frames->empty()) {
        p.add("frames", "must be a non-empty array of {\"folder\", \"start_s\"}" +
                            (frames == doc.end() ? std::string(" (it is missing)")
                                                 : ", got " + brief(*frames)));
        return s;
    }
    const auto count = doc.find("frame_count");
    if (count == doc.end() || !count->is_number_integer() || count->get<long long>() < 1)
        p.add("frame_count",
              "must be a positive integer" + (count == doc.end() ? std::string(" (it is missing)")
                                                                 : ", got " + brief(*count)));
    else if (static_cast<std::size_t>(count->get<long long>()) != frames->size())
        p.add("frame_count", "is " + std::to_string(count->get<long long>()) +
                                 " but \"frames\" lists " + std::to_string(frames->size()) +
                                 " frames");
    std::set<std::string> seen;
    for (std::size_t i = 0; i < frames->size(); ++i) {
        const auto& f = (*frames)[i];
        const std::string key = "frames[" + std::to_string(i) + "]";
        if (!f.is_object()) {
            p.add(key,
                  std::string("must be an object {\"folder\", \"start_s\"}, got ") + json_kind(f));
            continue;
        }
        sequence_frame fr;
        const auto folder = f.find("folder");
        if (folder == f.end() || !folder->is_string() ||
            !is_inside_folder(folder->get<std::string>()))
            p.add(key + ".folder", "must name a folder inside the sequence folder" +
                                       (folder == f.end() ? std::string(" (it is missing)")
                                                          : ", got " + brief(*folder)));
        else if (!seen.insert(std::filesystem::path(folder->get<std::string>())
                                  .lexically_normal()
                                  .string())
                      .second)
            p.add(key + ".folder", json_quoted(folder->get<std::string>()) +
                                       " is already an earlier frame's folder");
        else
            fr.folder = folder->get<std::string>();
        const auto start = f.find("start_s");
        if (start == f.end() || !start->is_number() || !std::isfinite(start->get<double>()))
            p.add(key + ".start_s", "must be a finite number of seconds" +
                                        (start == f.end() ? std::string(" (it is missing)")
                                                          : ", got " + brief(*start)));
        else
            fr.start_s = start->get<double>();
        if (i > 0 && !s.frames.empty() && !(fr.start_s > s.frames.back().start_s))
            p.add(key + ".start_s", "is " + brief(nlohmann::json(fr.start_s)) +
                                        " s, not after frame " + std::to_string(i - 1) + "'s " +
                                        brief(nlohmann::json(s.frames.back().start_s)) +
                                        " s: the start times must increase");
        s.frames.push_back(fr);
    }
    return s;
}

/// Why capture `m` cannot be a frame of a sequence whose first frame is `first`
/// (its size, layout or plan differ); empty if it can. The start times may
/// differ by a common shift (a later frame), not among the subframes.
inline std::string frame_mismatch(const capture_meta& first, const capture_meta& m) {
    auto num = [](double x) { return brief(nlohmann::json(x)); };
    if (m.width != first.width || m.height != first.height)
        return "is " + std::to_string(m.width) + " x " + std::to_string(m.height) +
               " pixels, the first frame " + std::to_string(first.width) + " x " +
               std::to_string(first.height);
    if (m.layout != first.layout || !(m.layout_params == first.layout_params))
        return "has layout \"" + m.layout + "\", the first frame \"" + first.layout +
               "\" (or other layout parameters)";
    if (m.illumination_hz != first.illumination_hz || m.exposure_s != first.exposure_s)
        return "has f_g = " + num(m.illumination_hz) + " Hz, T = " + num(m.exposure_s) +
               " s; the first frame f_g = " + num(first.illumination_hz) +
               " Hz, T = " + num(first.exposure_s) + " s";
    if (m.subframes.size() != first.subframes.size())
        return "has " + std::to_string(m.subframes.size()) + " subframes, the first frame " +
               std::to_string(first.subframes.size());
    if (!(m.illumination_harmonics == first.illumination_harmonics) ||
        !(m.sensor_harmonics == first.sensor_harmonics))
        return "has other nominal harmonics than the first frame";
    const double tolerance = 1e-9 * first.exposure_s + 1e-15;
    for (std::size_t j = 0; j < m.subframes.size(); ++j) {
        const auto& a = first.subframes[j];
        const auto& b = m.subframes[j];
        const std::string which = "subframe " + std::to_string(j) + " ";
        if (a.plane != b.plane || a.pixels != b.pixels || a.sensor != b.sensor ||
            !(a.layout_params == b.layout_params))
            return which + "sits elsewhere (plane, pixels, sensor) than in the first frame";
        if (a.sensor_frequency_hz != b.sensor_frequency_hz || a.phase_rad != b.phase_rad)
            return which + "has f = " + num(b.sensor_frequency_hz) +
                   " Hz, phase = " + num(b.phase_rad) +
                   " rad; the first frame f = " + num(a.sensor_frequency_hz) +
                   " Hz, phase = " + num(a.phase_rad) + " rad";
        const double da = a.start_s - first.subframes[0].start_s;
        const double db = b.start_s - m.subframes[0].start_s;
        if (std::fabs(da - db) > tolerance)
            return which + "starts " + num(db) + " s after subframe 0, in the first frame " +
                   num(da) + " s";
    }
    return {};
}

inline sequence_info load_sequence(const std::filesystem::path& dir, problem_list& p) {
    std::string text;
    try {
        text = read_file(dir / sequence_file);
    } catch (const io_error& e) {
        p.report(std::string(e.what()) + " (every sequence folder needs sequence.json)");
        return {};
    }
    const auto doc = parse_meta_text(text, p);
    if (!doc) return {};
    sequence_info s = parse_sequence(*doc, p);
    if (!p.empty()) return s;
    std::optional<capture_meta> first;
    for (std::size_t i = 0; i < s.frames.size(); ++i) {
        const auto folder = dir / s.frames[i].folder;
        const std::string key = "frames[" + std::to_string(i) + "].folder";
        std::error_code ec;
        if (!std::filesystem::is_directory(folder, ec)) {
            p.add(key, "names frame folder " + folder.string() + ", which does not exist");
            continue;
        }
        try {
            check_capture(folder);
            const capture_meta m = read_capture_meta(folder);
            if (!first)
                first = m;
            else if (const auto why = frame_mismatch(*first, m); !why.empty())
                p.report(folder.string() + ": frame " + std::to_string(i) + " " + why +
                         " (every frame of a sequence has the same size and plan)");
        } catch (const io_error& e) {
            p.report(folder.string() + ": frame " + std::to_string(i) +
                     " is not a valid capture: " + e.what());
        }
    }
    return s;
}

} // namespace detail

/// Reads sequence.json and checks the whole folder (every frame folder, and
/// that the frames share size and plan) without reading the frames' data;
/// throws io_error naming the first problem.
inline sequence_info read_sequence_info(const std::filesystem::path& dir) {
    problem_list p(detail::sequence_source(dir), false);
    return detail::load_sequence(dir, p);
}

/// Every problem of a sequence folder; empty if it is valid.
inline std::vector<std::string> validate_sequence(const std::filesystem::path& dir) {
    problem_list p(detail::sequence_source(dir), true);
    (void)detail::load_sequence(dir, p);
    return p.list();
}

/// The capture of frame `index` (read_capture of its folder).
inline capture read_sequence_frame(const std::filesystem::path& dir, const sequence_info& s,
                                   std::size_t index) {
    if (index >= s.frames.size())
        throw io_error(dir.string() + ": frame " + std::to_string(index) + " of a sequence of " +
                       std::to_string(s.frames.size()));
    return read_capture(dir / s.frames[index].folder);
}

/// sequence.json's text for `s` (checked as a reader would).
inline std::string sequence_text(const sequence_info& s, const std::filesystem::path& dir) {
    nlohmann::json doc;
    doc["format"] = sequence_format;
    doc["version"] = sequence_version;
    doc["frame_count"] = s.frames.size();
    doc["frames_per_second"] = s.frames_per_second;
    if (!s.clock.empty()) doc["clock"] = s.clock;
    doc["frames"] = nlohmann::json::array();
    for (const auto& f : s.frames)
        doc["frames"].push_back({{"folder", f.folder}, {"start_s", f.start_s}});
    problem_list p(detail::sequence_source(dir) + " (to be written)", false);
    (void)detail::parse_sequence(doc, p);
    return detail::dump_json(doc, detail::sequence_source(dir));
}

/// Writes a sequence folder atomically: `write_frame(i, folder)` writes frame
/// i's capture folder (write_capture, write_simulation, ...) at `folder`
/// inside the staging folder; then sequence.json is written and the staged
/// sequence is checked as read_sequence_info would check it. An existing
/// folder is replaced only with `overwrite`, and only if it is a sequence
/// folder (has sequence.json) or empty; any failure leaves it as it was.
inline void
write_sequence(const std::filesystem::path& dir, const sequence_info& s,
               const std::function<void(std::size_t, const std::filesystem::path&)>& write_frame,
               bool overwrite = false) {
    const std::string text = sequence_text(s, dir);
    write_folder_atomically(dir,
                            [&](const std::filesystem::path& staging) {
                                for (std::size_t i = 0; i < s.frames.size(); ++i)
                                    write_frame(i, staging / s.frames[i].folder);
                                write_file(staging / sequence_file, {text});
                                try {
                                    problem_list p(detail::sequence_source(staging), false);
                                    (void)detail::load_sequence(staging, p);
                                } catch (const io_error& e) {
                                    // name the target, not the staging folder nobody sees
                                    std::string m = e.what();
                                    const std::string from = staging.string(), to = dir.string();
                                    for (auto at = m.find(from); at != std::string::npos;
                                         at = m.find(from, at + to.size()))
                                        m.replace(at, from.size(), to);
                                    throw io_error(dir.string() +
                                                   ": the frames as written do not make a "
                                                   "sequence: " +
                                                   m);
                                }
                            },
                            {overwrite, sequence_file, "sequence"});
}

/// Writes captures in memory as a sequence folder (write_sequence).
inline void write_sequence(const std::filesystem::path& dir, const sequence_info& s,
                           const std::vector<capture>& frames, bool overwrite = false) {
    if (frames.size() != s.frames.size())
        throw io_error(dir.string() + ": " + std::to_string(frames.size()) +
                       " captures for a sequence of " + std::to_string(s.frames.size()) +
                       " frames");
    write_sequence(
        dir, s,
        [&](std::size_t i, const std::filesystem::path& folder) {
            write_capture(folder, frames[i]);
        },
        overwrite);
}

} // namespace dtof::io
