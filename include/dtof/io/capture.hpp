#pragma once
// The capture folder (capture-format.md, version 1): meta.json, raw.npy, the
// optional intensity file and the simulator's ground truth, read into and
// written from dtof::capture.
//
// Reading checks the whole contract (meta_json.hpp for meta.json; here the
// files): raw.npy must be little-endian float32 electrons or uint16 digital
// numbers (then "gain_e_per_dn" and "offset_dn" are required and
// electrons = gain * (dn - offset)), of shape [planes, height, width] matching
// meta.json, with every subframe's plane inside it. The intensity file (A + B,
// electrons) must be float32 of the same shape. Writing validates the same
// rules first and then writes the folder atomically (atomic_folder.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "../core/capture.hpp"
#include "../core/maps.hpp"
#include "atomic_folder.hpp"
#include "error.hpp"
#include "file.hpp"
#include "meta_json.hpp"
#include "npy.hpp"

namespace dtof::io {

/// The per-pixel maps of a capture folder or a result folder (float32
/// [height, width] files). Kept as a name; the type is dtof::velocity_depth_maps.
using pixel_maps = velocity_depth_maps;

/// The ground truth of a capture: the maps and the unsteady pixels.
using capture_truth = scene_truth;

inline constexpr const char* meta_file = "meta.json";
inline constexpr const char* truth_velocity_file = "truth_velocity.npy";
inline constexpr const char* truth_depth_file = "truth_depth.npy";
inline constexpr const char* truth_amplitude_file = "truth_amplitude.npy";
/// uint8 [height, width]: 1 where the pixel sees different surfaces during the
/// capture (scene_truth::unsteady), 0 elsewhere.
inline constexpr const char* truth_unsteady_file = "truth_unsteady.npy";
/// uint8 [height, width]: the object each pixel sees at the reference time,
/// k for the k-th name of truth_objects.json, 0 for none (scene_truth::object).
inline constexpr const char* truth_object_file = "truth_object.npy";
/// {"format": "dtof-truth-objects", "version": 1, "objects": [names]}.
inline constexpr const char* truth_objects_file = "truth_objects.json";

namespace detail {

namespace fs = std::filesystem;

inline std::optional<nlohmann::json> load_meta_document(const fs::path& dir, problem_list& p) {
    std::string text;
    try {
        text = read_file(dir / meta_file);
    } catch (const io_error& e) {
        p.report(std::string(e.what()) + " (every capture folder needs meta.json)");
        return std::nullopt;
    }
    return parse_meta_text(text, p);
}

/// Checks the header of a [planes, height, width] file named by meta key `key`.
inline std::optional<npy_header> check_planes_file(const fs::path& dir, const std::string& name,
                                                   const char* key, const capture_meta& m,
                                                   problem_list& p, bool allow_dn) {
    const fs::path file = dir / name;
    npy_header h;
    try {
        h = read_npy_header(file);
    } catch (const io_error& e) {
        p.report(std::string(e.what()) + " (named by meta.json \"" + key + "\")");
        return std::nullopt;
    }
    const std::string f = file.string();
    bool ok = true;
    if (!(h.dtype == npy_dtype::f4 || (allow_dn && h.dtype == npy_dtype::u2))) {
        p.report(f + ": dtype '" + std::string(npy_descr(h.dtype)) + "' (" +
                 std::string(npy_type_name(h.dtype)) +
                 ") is not allowed: expected '<f4' electrons" +
                 (allow_dn ? " or '<u2' digital numbers" : ""));
        ok = false;
    }
    if (h.shape.size() != 3) {
        p.report(f + ": shape " + format_shape(h.shape) + " is not (planes, height, width) = (*, " +
                 std::to_string(m.height) + ", " + std::to_string(m.width) + ")");
        return std::nullopt;
    }
    if (h.shape[0] == 0) {
        p.report(f + ": has no planes (shape " + format_shape(h.shape) + ")");
        ok = false;
    }
    if (m.height > 0 && h.shape[1] != static_cast<std::size_t>(m.height)) {
        p.report(f + ": shape " + format_shape(h.shape) + " has height " +
                 std::to_string(h.shape[1]) + " (axis 1) but meta.json \"height\" is " +
                 std::to_string(m.height));
        ok = false;
    }
    if (m.width > 0 && h.shape[2] != static_cast<std::size_t>(m.width)) {
        p.report(f + ": shape " + format_shape(h.shape) + " has width " +
                 std::to_string(h.shape[2]) + " (axis 2) but meta.json \"width\" is " +
                 std::to_string(m.width));
        ok = false;
    }
    if (!ok) return std::nullopt;
    return h;
}

inline raw_planes planes_of(const npy_header& h, std::vector<float> electrons) {
    raw_planes r;
    r.planes = static_cast<int>(h.shape[0]);
    r.height = static_cast<int>(h.shape[1]);
    r.width = static_cast<int>(h.shape[2]);
    r.pixels = std::move(electrons);
    return r;
}

/// The fuller bucket of a sample, (A + B + |A - B|) / 2, cannot hold more than
/// "full_well_e" (within one ADC step and six read-noise sigmas, which a full
/// bucket still gets): a capture that says otherwise has a wrong full well or
/// wrong planes, and its saturation test would be wrong too.
inline void check_full_well(const capture& c, problem_list& p) {
    const auto& m = c.meta;
    if (!m.full_well_e || c.intensity.pixels.size() != c.raw.pixels.size()) return;
    const double step = m.adc_step_e.value_or(m.gain_e_per_dn.value_or(0.0));
    const double limit = *m.full_well_e * (1.0 + 1e-6) + step + 6.0 * m.read_noise_e.value_or(0.0);
    for (std::size_t i = 0; i < c.raw.pixels.size(); ++i) {
        const double bucket =
            0.5 * (static_cast<double>(c.intensity.pixels[i]) + std::fabs(c.raw.pixels[i]));
        if (bucket > limit) {
            const std::size_t plane_size = static_cast<std::size_t>(m.width) * m.height;
            const std::size_t k = i % plane_size;
            p.add("full_well_e",
                  std::to_string(*m.full_well_e) + " electrons is below a recorded bucket: plane " +
                      std::to_string(i / plane_size) + ", pixel (" + std::to_string(k % m.width) +
                      ", " + std::to_string(k / m.width) + ") holds " + std::to_string(bucket) +
                      " electrons ((A + B + |A - B|) / 2 from the intensity and raw "
                      "planes)");
            return;
        }
    }
}

/// Reads (or, without `load_data`, only checks) a capture folder.
inline capture load_capture(const fs::path& dir, problem_list& p, bool load_data,
                            nlohmann::json* extra) {
    capture c;
    const auto doc = load_meta_document(dir, p);
    if (!doc) return c;
    c.meta = parse_capture_meta(*doc, p, extra);
    const capture_meta& m = c.meta;
    const bool meta_ok = p.empty();

    // Only look for the raw file meta.json actually names (a bad "raw" is already reported).
    const auto raw_key = doc->is_object() ? doc->find("raw") : doc->end();
    const bool raw_named = raw_key != doc->end() && raw_key->is_string() &&
                           detail::is_inside_folder(raw_key->get<std::string>());
    const auto raw =
        raw_named ? check_planes_file(dir, m.raw, "raw", m, p, true) : std::optional<npy_header>{};
    if (raw) {
        const auto planes = raw->shape[0];
        for (std::size_t j = 0; j < m.subframes.size(); ++j)
            if (static_cast<std::size_t>(m.subframes[j].plane) >= planes)
                p.add("subframes[" + std::to_string(j) + "].plane",
                      std::to_string(m.subframes[j].plane) + " is out of range: " + m.raw +
                          " has " + std::to_string(planes) + " planes (0.." +
                          std::to_string(planes - 1) + ")");
        if (raw->dtype == npy_dtype::u2) {
            if (!m.gain_e_per_dn)
                p.add("gain_e_per_dn", "is missing: " + m.raw +
                                           " holds uint16 digital numbers, so \"gain_e_per_dn\" "
                                           "and \"offset_dn\" are required");
            if (!m.offset_dn)
                p.add("offset_dn", "is missing: " + m.raw +
                                       " holds uint16 digital numbers, so \"gain_e_per_dn\" and "
                                       "\"offset_dn\" are required");
        }
    }
    std::optional<npy_header> intensity;
    if (m.intensity) {
        intensity = check_planes_file(dir, *m.intensity, "intensity", m, p, false);
        std::error_code ec;
        if (intensity && raw && fs::equivalent(dir / m.raw, dir / *m.intensity, ec))
            p.add("intensity", detail::json_quoted(*m.intensity) + " is the same file as " + m.raw +
                                   " (a link): the intensity planes need a file of "
                                   "their own");
        else if (intensity && raw && intensity->shape != raw->shape)
            p.report((dir / *m.intensity).string() + ": shape " + format_shape(intensity->shape) +
                     " differs from " + m.raw + "'s " + format_shape(raw->shape));
    }
    if (!load_data || !meta_ok || !p.empty() || !raw) return c;

    const fs::path raw_path = dir / m.raw;
    if (raw->dtype == npy_dtype::f4) {
        c.raw = planes_of(*raw, read_npy<float>(raw_path).data);
    } else {
        auto dn = read_npy<std::uint16_t>(raw_path).data;
        // The conversion to electrons (in double, rounded once to float).
        std::vector<float> e = detail::sized_vector<float>(dn.size());
        const double gain = *m.gain_e_per_dn, offset = *m.offset_dn;
        for (std::size_t i = 0; i < dn.size(); ++i)
            e[i] = static_cast<float>(gain * (static_cast<double>(dn[i]) - offset));
        c.raw = planes_of(*raw, std::move(e));
        c.raw_dn = std::move(dn);
    }
    if (intensity) {
        c.intensity = planes_of(*intensity, read_npy<float>(dir / *m.intensity).data);
        check_full_well(c, p);
    }
    return c;
}

inline std::string meta_source(const fs::path& dir) {
    return (dir / meta_file).string();
}

} // namespace detail

/// Reads and checks meta.json alone (not the data files). Unknown top-level
/// keys go to `extra` if given.
inline capture_meta read_capture_meta(const std::filesystem::path& dir,
                                      nlohmann::json* extra = nullptr) {
    problem_list p(detail::meta_source(dir), false);
    const auto doc = detail::load_meta_document(dir, p);
    return parse_capture_meta(*doc, p, extra);
}

/// Reads a whole capture folder; throws io_error naming the first problem.
inline capture read_capture(const std::filesystem::path& dir, nlohmann::json* extra = nullptr) {
    problem_list p(detail::meta_source(dir), false);
    return detail::load_capture(dir, p, true, extra);
}

/// Every problem of a capture folder (meta.json, the data files' headers and
/// sizes, the truth files' shapes), without reading the data; empty if valid.
inline std::vector<std::string> validate_capture(const std::filesystem::path& dir) {
    problem_list p(detail::meta_source(dir), true);
    const capture c = detail::load_capture(dir, p, false, nullptr);
    if (c.meta.width > 0 && c.meta.height > 0) {
        const std::vector<std::size_t> hw{static_cast<std::size_t>(c.meta.height),
                                          static_cast<std::size_t>(c.meta.width)};
        const std::pair<const char*, npy_dtype> truth_files[] = {
            {truth_velocity_file, npy_dtype::f4},
            {truth_depth_file, npy_dtype::f4},
            {truth_amplitude_file, npy_dtype::f4},
            {truth_unsteady_file, npy_dtype::u1},
            {truth_object_file, npy_dtype::u1}};
        for (const auto& [name, dtype] : truth_files) {
            const auto file = dir / name;
            if (!std::filesystem::exists(file)) continue;
            try {
                const auto h = read_npy_header(file);
                if (h.dtype != dtype)
                    p.report(file.string() + ": dtype '" + std::string(npy_descr(h.dtype)) +
                             "', expected '" + std::string(npy_descr(dtype)) + "'");
                if (h.shape != hw)
                    p.report(file.string() + ": shape " + format_shape(h.shape) + ", expected " +
                             format_shape(hw) + " (height, width)");
            } catch (const io_error& e) {
                p.report(e.what());
            }
        }
        if (std::filesystem::exists(dir / truth_object_file) !=
            std::filesystem::exists(dir / truth_objects_file))
            p.report((dir / truth_object_file).string() + " and " + truth_objects_file +
                     " go together: one of them is missing");
    }
    return p.list();
}

/// Throws io_error with the first problem of validate_capture, if any.
inline void check_capture(const std::filesystem::path& dir) {
    problem_list p(detail::meta_source(dir), false);
    (void)detail::load_capture(dir, p, false, nullptr);
}

/// The ground truth next to a capture, if the folder has any truth map file
/// (the maps without a file stay empty). Each map file must be float32
/// [height, width]; truth_unsteady.npy, if present, uint8 [height, width] of
/// 0 and 1; truth_object.npy, if present, uint8 [height, width] of 0 to the
/// number of names in truth_objects.json, which must be beside it.
inline std::optional<capture_truth> read_capture_truth(const std::filesystem::path& dir) {
    const capture_meta m = read_capture_meta(dir);
    capture_truth t;
    const std::vector<std::size_t> hw{static_cast<std::size_t>(m.height),
                                      static_cast<std::size_t>(m.width)};
    bool any = false;
    auto load = [&](const char* name, image_buffer<float>& out) {
        const auto file = dir / name;
        if (!std::filesystem::exists(file)) return;
        out = image_buffer<float>(m.width, m.height, read_npy<float>(file, hw).data);
        any = true;
    };
    load(truth_velocity_file, t.velocity_mps);
    load(truth_depth_file, t.depth_m);
    load(truth_amplitude_file, t.amplitude);
    if (!any) return std::nullopt;
    if (const auto file = dir / truth_unsteady_file; std::filesystem::exists(file)) {
        t.unsteady =
            image_buffer<std::uint8_t>(m.width, m.height, read_npy<std::uint8_t>(file, hw).data);
        for (std::size_t i = 0; i < t.unsteady.pixels.size(); ++i)
            if (t.unsteady.pixels[i] > 1)
                throw io_error(file.string() + ": value " + std::to_string(t.unsteady.pixels[i]) +
                               " at pixel " + std::to_string(i) +
                               ", expected 0 (steady) or 1 (unsteady)");
    }
    const auto object_file = dir / truth_object_file, names_file = dir / truth_objects_file;
    const bool has_map = std::filesystem::exists(object_file),
               has_names = std::filesystem::exists(names_file);
    if (has_map != has_names)
        throw io_error((has_map ? names_file : object_file).string() + ": missing; " +
                       truth_object_file + " and " + truth_objects_file + " go together");
    if (has_map) {
        nlohmann::json doc;
        try {
            doc = nlohmann::json::parse(read_file(names_file));
        } catch (const nlohmann::json::exception& e) {
            throw io_error(names_file.string() + ": not JSON: " + e.what());
        }
        if (!doc.is_object() || !doc.contains("format") || doc["format"] != "dtof-truth-objects" ||
            !doc.contains("objects") || !doc["objects"].is_array())
            throw io_error(names_file.string() +
                           ": expected {\"format\": \"dtof-truth-objects\", \"version\": 1, "
                           "\"objects\": [names]}");
        for (const auto& n : doc["objects"]) {
            if (!n.is_string())
                throw io_error(names_file.string() + ": \"objects\" must hold names (strings)");
            t.objects.push_back(n.get<std::string>());
        }
        t.object = image_buffer<std::uint8_t>(m.width, m.height,
                                              read_npy<std::uint8_t>(object_file, hw).data);
        for (std::size_t i = 0; i < t.object.pixels.size(); ++i)
            if (t.object.pixels[i] > t.objects.size())
                throw io_error(object_file.string() + ": value " +
                               std::to_string(t.object.pixels[i]) + " at pixel " +
                               std::to_string(i) + ", but " + truth_objects_file + " names " +
                               std::to_string(t.objects.size()) + " objects");
    }
    return t;
}

namespace detail {

template <class T>
void check_map(const std::string& where, const char* name, const image_buffer<T>& v, int width,
               int height, bool required) {
    if (v.empty() && v.pixels.empty() && !required) return;
    const std::size_t want = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    if (!v.same_size(width, height))
        throw io_error(where + ": " + name + " is " + std::to_string(v.width) + " x " +
                       std::to_string(v.height) + ", expected width x height = " +
                       std::to_string(width) + " x " + std::to_string(height));
    if (!v.contiguous() || v.pixels.size() != want)
        throw io_error(where + ": " + name + " has " + std::to_string(v.pixels.size()) +
                       " values, expected height x width = " + std::to_string(height) + " x " +
                       std::to_string(width) + " = " + std::to_string(want));
}

inline std::string dump_json(const nlohmann::json& doc, const std::string& where) {
    try {
        return doc.dump(2) + "\n";
    } catch (const nlohmann::json::exception& e) {
        throw io_error(where + ": cannot serialise: " + e.what());
    }
}

inline void check_planes(const std::string& where, const char* what, const raw_planes& r,
                         const capture_meta& m) {
    if (r.height != m.height || r.width != m.width)
        throw io_error(where + ": " + what + " planes are " + std::to_string(r.width) + " x " +
                       std::to_string(r.height) + " but meta width x height is " +
                       std::to_string(m.width) + " x " + std::to_string(m.height));
    if (r.planes < m.plane_count() || r.planes < 1)
        throw io_error(where + ": " + what + " has " + std::to_string(r.planes) +
                       " planes but the subframes use " + std::to_string(m.plane_count()));
    const std::size_t want = static_cast<std::size_t>(r.planes) * r.height * r.width;
    if (r.pixels.size() != want)
        throw io_error(where + ": " + what + " holds " + std::to_string(r.pixels.size()) +
                       " values, expected planes x height x width = " + std::to_string(want));
}

/// Validates meta (+ extra) as a reader would and returns the meta.json text.
inline std::string checked_meta_text(const std::filesystem::path& dir, const capture_meta& m,
                                     const nlohmann::json& extra) {
    const nlohmann::json doc = capture_meta_to_json(m, extra);
    problem_list p(meta_source(dir) + " (to be written)", false);
    (void)parse_capture_meta(doc, p);
    return dump_json(doc, meta_source(dir));
}

inline void write_truth_files(const std::filesystem::path& staging, const capture_truth& t) {
    const std::vector<std::size_t> hw{static_cast<std::size_t>(t.height()),
                                      static_cast<std::size_t>(t.width())};
    auto put = [&](const char* name, const image_buffer<float>& v) {
        if (!v.empty()) write_npy_file(staging / name, hw, std::span<const float>(v.pixels));
    };
    put(truth_velocity_file, t.velocity_mps);
    put(truth_depth_file, t.depth_m);
    put(truth_amplitude_file, t.amplitude);
    if (!t.unsteady.empty())
        write_npy_file(staging / truth_unsteady_file, hw,
                       std::span<const std::uint8_t>(t.unsteady.pixels));
    if (!t.object.empty()) {
        write_npy_file(staging / truth_object_file, hw,
                       std::span<const std::uint8_t>(t.object.pixels));
        const nlohmann::json doc = {
            {"format", "dtof-truth-objects"}, {"version", 1}, {"objects", t.objects}};
        write_file(staging / truth_objects_file, {doc.dump(2) + "\n"});
    }
}

inline void check_truth(const std::string& where, const capture_truth& t, const capture_meta& m) {
    for (const auto* map : {&t.velocity_mps, &t.depth_m, &t.amplitude})
        if (!map->empty() && !map->same_size(m.width, m.height))
            throw io_error(where + ": truth maps are " + std::to_string(map->width) + " x " +
                           std::to_string(map->height) + " but the capture is " +
                           std::to_string(m.width) + " x " + std::to_string(m.height));
    check_map(where, "truth velocity", t.velocity_mps, m.width, m.height, false);
    check_map(where, "truth depth", t.depth_m, m.width, m.height, false);
    check_map(where, "truth amplitude", t.amplitude, m.width, m.height, false);
    check_map(where, "truth unsteady", t.unsteady, m.width, m.height, false);
    check_map(where, "truth object", t.object, m.width, m.height, false);
    for (std::uint8_t k : t.object.pixels)
        if (k > t.objects.size())
            throw io_error(where + ": the truth's object map holds " + std::to_string(k) +
                           " but names " + std::to_string(t.objects.size()) + " objects");
    if (!t.unsteady.empty() && t.empty())
        throw io_error(where + ": an unsteady-pixel map without truth maps");
}

} // namespace detail

/// Writes a capture folder atomically: meta.json, raw.npy as float32 electrons
/// [planes, height, width], the intensity file when `cap.intensity` holds data
/// (named by meta.intensity, default "intensity.npy"), and the truth files when
/// `truth` is given. An existing folder is replaced only with `overwrite` and
/// only if it is a capture folder (has meta.json) or empty. Keys of `extra`
/// that the format does not define are written into meta.json as they are.
/// `more_files`, if given, writes further files into the staging folder
/// (durably), so they appear with the capture or not at all.
inline void
write_capture(const std::filesystem::path& dir, const capture& cap,
              const capture_truth* truth = nullptr, bool overwrite = false,
              const nlohmann::json& extra = nlohmann::json::object(),
              const std::function<void(const std::filesystem::path& staging)>& more_files = {}) {
    capture_meta m = cap.meta;
    const bool has_intensity = !cap.intensity.pixels.empty();
    if (has_intensity && !m.intensity) m.intensity = "intensity.npy";
    const std::string where = dir.string();
    if (m.intensity && !has_intensity)
        throw io_error(where + ": meta names an intensity file \"" + *m.intensity +
                       "\" but the capture holds no intensity planes");
    const std::string meta_text = detail::checked_meta_text(dir, m, extra);
    detail::check_planes(where, "raw", cap.raw, m);
    if (has_intensity) {
        detail::check_planes(where, "intensity", cap.intensity, m);
        if (cap.intensity.planes != cap.raw.planes)
            throw io_error(where + ": intensity has " + std::to_string(cap.intensity.planes) +
                           " planes, raw has " + std::to_string(cap.raw.planes));
    }
    if (truth) detail::check_truth(where, *truth, m);

    write_folder_atomically(
        dir,
        [&](const std::filesystem::path& staging) {
            write_file(staging / meta_file, {meta_text});
            const std::vector<std::size_t> shape{static_cast<std::size_t>(cap.raw.planes),
                                                 static_cast<std::size_t>(cap.raw.height),
                                                 static_cast<std::size_t>(cap.raw.width)};
            const auto raw_path = staging / m.raw;
            std::filesystem::create_directories(raw_path.parent_path());
            detail::write_npy_file(raw_path, shape, std::span<const float>(cap.raw.pixels));
            if (has_intensity) {
                const auto in_path = staging / *m.intensity;
                std::filesystem::create_directories(in_path.parent_path());
                detail::write_npy_file(in_path, shape, std::span<const float>(cap.intensity.pixels),
                                       true);
            }
            if (truth) detail::write_truth_files(staging, *truth);
            if (more_files) more_files(staging);
        },
        {overwrite, meta_file, "capture"});
}

/// Writes a capture whose raw planes are uint16 digital numbers, as a camera
/// delivers them ([planes, height, width], row-major); meta must carry
/// gain_e_per_dn and offset_dn. Otherwise as write_capture.
inline void write_capture_dn(const std::filesystem::path& dir, const capture_meta& meta, int planes,
                             std::span<const std::uint16_t> raw_dn, bool overwrite = false,
                             const nlohmann::json& extra = nlohmann::json::object()) {
    const std::string where = dir.string();
    if (!meta.gain_e_per_dn || !meta.offset_dn)
        throw io_error(where +
                       ": a uint16 raw file needs \"gain_e_per_dn\" and \"offset_dn\" in meta");
    if (meta.intensity)
        throw io_error(where + ": write_capture_dn writes no intensity file; clear meta.intensity");
    const std::string meta_text = detail::checked_meta_text(dir, meta, extra);
    if (planes < std::max(1, meta.plane_count()))
        throw io_error(where + ": " + std::to_string(planes) +
                       " raw planes but the subframes use " + std::to_string(meta.plane_count()));
    const std::vector<std::size_t> shape{static_cast<std::size_t>(planes),
                                         static_cast<std::size_t>(meta.height),
                                         static_cast<std::size_t>(meta.width)};
    if (raw_dn.size() != shape[0] * shape[1] * shape[2])
        throw io_error(where + ": " + std::to_string(raw_dn.size()) +
                       " raw values, expected planes x height x width = " +
                       std::to_string(shape[0] * shape[1] * shape[2]));
    write_folder_atomically(dir,
                            [&](const std::filesystem::path& staging) {
                                write_file(staging / meta_file, {meta_text});
                                const auto raw_path = staging / meta.raw;
                                std::filesystem::create_directories(raw_path.parent_path());
                                detail::write_npy_file(raw_path, shape, raw_dn);
                            },
                            {overwrite, meta_file, "capture"});
}

namespace detail {

/// Text for people, built line by line with printf formats.
struct text_lines {
    std::string text;
    /// One formatted piece (at most 319 characters).
    template <class... A>
    static std::string format(const char* fmt, A... args) {
        if constexpr (sizeof...(A) == 0) {
            return fmt; // no conversions to make
        } else {
            char buf[320];
            std::snprintf(buf, sizeof buf, fmt, args...);
            return buf;
        }
    }
    /// Appends one formatted line.
    template <class... A>
    void operator()(const char* fmt, A... args) {
        text += format(fmt, args...);
        text += '\n';
    }
};

/// Harmonics as " n=1 (amplitude, phase rad) n=2 (...)".
inline std::string harmonics_text(const std::vector<harmonic>& hs) {
    std::string s;
    for (std::size_t n = 0; n < hs.size(); ++n)
        s += text_lines::format(" n=%zu (%.4g, %.4g rad)", n + 1, hs[n].amplitude, hs[n].phase_rad);
    return s;
}

/// Layout parameters as " key=value key=\"text\"".
inline std::string layout_parameters_text(const layout_parameters& p) {
    std::string s;
    for (const auto& [k, v] : p.items()) {
        if (const auto* x = std::get_if<double>(&v))
            s += text_lines::format(" %s=%.17g", k.c_str(), *x);
        else
            s += " " + k + "=\"" + std::get<std::string>(v) + "\"";
    }
    return s;
}

} // namespace detail

/// A human-readable summary of a capture's metadata (what `dtof info` prints).
inline std::string describe(const capture_meta& m) {
    detail::text_lines line;
    line("capture: %d x %d pixels, layout \"%s\", %zu subframes on %d planes", m.width, m.height,
         m.layout.c_str(), m.subframes.size(), m.plane_count());
    const double k = m.illumination_hz * m.exposure_s;
    line("exposure T = %.9g s; illumination f_g = %.12g Hz (f_g T = %.6f)", m.exposure_s,
         m.illumination_hz, k);
    auto harmonics = [&](const char* what, const std::vector<harmonic>& hs) {
        if (hs.size() == 1 && hs[0].phase_rad == 0.0) {
            line("%s: a single harmonic (sinusoid), amplitude %.6g", what, hs[0].amplitude);
            return;
        }
        line.text += std::string(what) + ":" + detail::harmonics_text(hs) + "\n";
    };
    harmonics("illumination harmonics", m.illumination_harmonics);
    harmonics("sensor harmonics", m.sensor_harmonics);
    line("reference time (depth reported at): %.9g s", m.reference_time_s);
    line("%-3s %-5s %-6s %-6s %-22s %-14s %-10s %-12s %s", "#", "plane", "pixels", "sensor",
         "sensor f [Hz]", "f - f_g [Hz]", "f T - k", "phase [rad]", "start [s]");
    for (std::size_t j = 0; j < m.subframes.size(); ++j) {
        const auto& s = m.subframes[j];
        const char* px = detail::pixel_set_name(s.pixels);
        line("%-3zu %-5d %-6s %-6d %-22.17g %-14.6g %-10.4f %-12.6f %.9g", j, s.plane, px, s.sensor,
             s.sensor_frequency_hz, s.sensor_frequency_hz - m.illumination_hz,
             s.sensor_frequency_hz * m.exposure_s - k, s.phase_rad, s.start_s);
        if (!s.layout_params.empty())
            line("    layout parameters:%s",
                 detail::layout_parameters_text(s.layout_params).c_str());
    }
    if (!m.layout_params.empty())
        line("layout parameters:%s", detail::layout_parameters_text(m.layout_params).c_str());
    {
        // exposure slots: subframes starting together are exposed together
        std::vector<double> starts;
        for (const auto& s : m.subframes)
            if (std::find(starts.begin(), starts.end(), s.start_s) == starts.end())
                starts.push_back(s.start_s);
        const auto [lo, hi] = std::minmax_element(starts.begin(), starts.end());
        if (!starts.empty())
            line("exposure slots: %zu; the capture spans %.9g s (first start to last end)",
                 starts.size(), *hi - *lo + m.exposure_s);
    }
    if (m.gain_e_per_dn || m.offset_dn)
        line("raw: %s (if uint16: electrons = %.6g * (dn - %.6g))", m.raw.c_str(),
             m.gain_e_per_dn.value_or(0.0), m.offset_dn.value_or(0.0));
    else
        line("raw: %s (float32 electrons)", m.raw.c_str());
    if (m.intensity) line("intensity (A + B): %s", m.intensity->c_str());
    if (m.full_well_e) line("full well: %.6g electrons", *m.full_well_e);
    if (m.camera)
        line("camera: focal %.6g px, principal point (%.6g, %.6g)", m.camera->focal_px,
             m.camera->cx, m.camera->cy);
    if (m.registration) {
        const auto& a = m.registration->m;
        line("registration (sensor 1 -> 0): [[%.6g, %.6g, %.6g], [%.6g, %.6g, %.6g]]", a[0], a[1],
             a[2], a[3], a[4], a[5]);
    }
    return line.text;
}

} // namespace dtof::io
