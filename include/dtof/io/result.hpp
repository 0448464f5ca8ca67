#pragma once
// The result folder (capture-format.md, "A result folder"): velocity.npy,
// depth.npy, amplitude.npy (float32 [height, width], NaN where invalid),
// result.json (what was run and how well), the colour-mapped PNGs
// velocity.png, depth.png, amplitude.png, and the overview sheet.png (the
// three maps, the velocity sigma and the reasons on one page, sheet.hpp).
// Written atomically; an existing result folder is replaced only once the new
// one is complete.
#include <exception>
#include <filesystem>
#include <iterator>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atomic_folder.hpp"
#include "capture.hpp"
#include "colormap.hpp"
#include "error.hpp"
#include "file.hpp"
#include "meta_json.hpp"
#include "npy.hpp"
#include "png.hpp"
#include "sheet.hpp"

namespace dtof::io {

/// The maps a reconstruction produces: velocity, depth and amplitude
/// (required when writing), and optionally their 1-sigma maps
/// (velocity_sigma.npy, depth_sigma.npy, float32) and the per-pixel reason
/// (reason.npy, uint8, the codes of dtof::pixel_reason).
struct result_maps : velocity_depth_maps {
    image_buffer<float> velocity_sigma_mps, depth_sigma_m;
    image_buffer<std::uint8_t> reason;
};

inline constexpr const char* result_file = "result.json";

/// How the result images are drawn. Unset ranges are chosen by auto_range
/// from the valid pixels (the finite values): symmetric about zero for
/// velocity, percentiles for depth, from zero for amplitude and sigma, each
/// ignoring `clip_percent` of outliers.
struct result_images {
    int scale = 0; ///< integer upscaling; 0 picks one
    std::optional<display_range> velocity_range;
    std::optional<display_range> depth_range;
    std::optional<display_range> amplitude_range;
    std::optional<display_range> velocity_sigma_range;
    double clip_percent = 1.0;
    std::string amplitude_unit = "e-";
    bool sheet = true;              ///< write sheet.png
    std::string sheet_title;        ///< its first line; empty: "result"
    std::vector<std::string> notes; ///< lines under the title (what the numbers are over)
};

inline constexpr const char* sheet_file = "sheet.png";

namespace detail {

/// The maps of a result folder as write_result takes them, without copies:
/// views of maps held elsewhere (a reconstruction's, or result_maps).
struct result_parts {
    const velocity_depth_maps& maps;
    const image_buffer<float>& velocity_sigma_mps;
    const image_buffer<float>& depth_sigma_m;
    std::span<const std::uint8_t> reason; ///< the codes; empty for none
    int reason_width = 0, reason_height = 0;
    /// The velocity before denoising, when `maps` holds the denoised one: the
    /// sheet shows both side by side in one range; nullptr or empty: none.
    const image_buffer<float>* raw_velocity = nullptr;
};

inline void write_result_parts(const std::filesystem::path& dir, const result_parts& parts,
                               const nlohmann::json& info, const result_images& images,
                               bool overwrite) {
    const std::string where = dir.string();
    const velocity_depth_maps& maps = parts.maps;
    const int width = maps.width(), height = maps.height();
    if (width <= 0 || height <= 0)
        throw io_error(where + ": result size " + std::to_string(width) + " x " +
                       std::to_string(height) + " must be positive");
    check_map(where, "velocity", maps.velocity_mps, width, height, true);
    check_map(where, "depth", maps.depth_m, width, height, true);
    check_map(where, "amplitude", maps.amplitude, width, height, true);
    check_map(where, "velocity_sigma", parts.velocity_sigma_mps, width, height, false);
    check_map(where, "depth_sigma", parts.depth_sigma_m, width, height, false);
    const std::size_t pixels = static_cast<std::size_t>(width) * height;
    if (!parts.reason.empty() && (parts.reason.size() != pixels || parts.reason_width != width ||
                                  parts.reason_height != height))
        throw io_error(where + ": the reason map has " + std::to_string(parts.reason.size()) +
                       " values for " + std::to_string(pixels) + " pixels");
    if (!info.is_object() && !info.is_null())
        throw io_error(where + ": result.json must be a JSON object, got " + json_kind(info));
    const std::string info_text =
        dump_json(info.is_null() ? nlohmann::json::object() : info, (dir / result_file).string());

    struct plot {
        const char* name;
        const image_buffer<float>* data;
        colormap map;
        range_kind kind;
        std::optional<display_range> range;
        std::string label;
    };
    const bool has_raw = parts.raw_velocity && !parts.raw_velocity->empty();
    if (has_raw) check_map(where, "raw velocity", *parts.raw_velocity, width, height, true);
    const plot plots[] = {
        {"velocity", &maps.velocity_mps, colormap::diverging_blue_red, range_kind::symmetric,
         images.velocity_range, has_raw ? "velocity, denoised [m/s]" : "velocity [m/s]"},
        {"depth", &maps.depth_m, colormap::viridis, range_kind::percentile, images.depth_range,
         "depth [m]"},
        {"amplitude", &maps.amplitude, colormap::viridis, range_kind::from_zero,
         images.amplitude_range, "amplitude [" + images.amplitude_unit + "]"},
    };
    struct npy_map {
        const char* name;
        std::span<const float> values;
    };
    std::vector<npy_map> npys;
    for (const auto& p : plots)
        npys.push_back({p.name, p.data->pixels});
    if (!parts.velocity_sigma_mps.empty())
        npys.push_back({"velocity_sigma", parts.velocity_sigma_mps.pixels});
    if (!parts.depth_sigma_m.empty()) npys.push_back({"depth_sigma", parts.depth_sigma_m.pixels});
    const std::vector<std::size_t> hw{static_cast<std::size_t>(height),
                                      static_cast<std::size_t>(width)};
    const std::size_t n_plots = std::size(plots);
    const bool has_reason = !parts.reason.empty();
    // The ranges once, for the single-map PNGs and the sheet alike.
    display_range ranges[std::size(plots)];
    for (std::size_t i = 0; i < n_plots; ++i)
        ranges[i] = plots[i].range
                        ? *plots[i].range
                        : auto_range(plots[i].data->pixels, plots[i].kind, images.clip_percent);
    const bool has_sheet = images.sheet;
    // The tasks: the images first (range, colours, deflate: the CPU's work),
    // then the maps, the reasons and result.json (a copy to the page cache and
    // a wait on the device each). Every file is flushed (fsync) by its own
    // task as soon as it is written, so the device's work and the waits on it
    // overlap the images' encoding and one another (concurrent fsyncs share
    // the journal commits and cache flushes); the staging folder's names are
    // flushed last, by write_folder_atomically (staged_files::flushed).
    const std::size_t tasks =
        n_plots + npys.size() + (has_reason ? 1 : 0) + (has_sheet ? 1 : 0) + 1;
    write_folder_atomically(
        dir,
        [&](const std::filesystem::path& staging) {
            std::vector<std::exception_ptr> failures(tasks);
            run_concurrently(tasks, tasks, [&](const std::size_t task) {
                std::size_t i = task;
                try {
                    if (i < n_plots) {
                        const plot& p = plots[i];
                        const auto png = staging / (std::string(p.name) + ".png");
                        const std::span<const float> data(p.data->pixels);
                        std::string bytes;
                        try {
                            bytes = encode_png(render_map(data, width, height,
                                                          {p.map, ranges[i], p.label, images.scale})
                                                   .image);
                        } catch (const io_error& e) {
                            throw io_error((dir / (std::string(p.name) + ".png")).string() + ": " +
                                           e.what());
                        }
                        write_file(png, {bytes}, true);
                        return;
                    }
                    i -= n_plots;
                    if (i < npys.size()) {
                        write_npy_file(staging / (std::string(npys[i].name) + ".npy"), hw,
                                       npys[i].values, true);
                        return;
                    }
                    i -= npys.size();
                    if (has_reason && i == 0) {
                        write_npy_file(staging / "reason.npy", hw, parts.reason, true);
                        return;
                    }
                    if (has_reason) --i;
                    if (has_sheet && i == 0) {
                        sheet_parts sp{width,
                                       height,
                                       {},
                                       parts.reason,
                                       images.notes,
                                       images.sheet_title.empty() ? "result" : images.sheet_title};
                        if (has_raw)
                            sp.maps.push_back({parts.raw_velocity->pixels,
                                               {plots[0].map, ranges[0], "velocity, raw [m/s]"}});
                        for (std::size_t k = 0; k < n_plots; ++k)
                            sp.maps.push_back(
                                {plots[k].data->pixels, {plots[k].map, ranges[k], plots[k].label}});
                        if (!parts.velocity_sigma_mps.empty())
                            sp.maps.push_back(
                                {parts.velocity_sigma_mps.pixels,
                                 {colormap::viridis,
                                  images.velocity_sigma_range
                                      ? *images.velocity_sigma_range
                                      : auto_range(parts.velocity_sigma_mps.pixels,
                                                   range_kind::from_zero, images.clip_percent),
                                  "velocity sigma [m/s]"}});
                        std::string bytes;
                        try {
                            bytes = encode_png(render_sheet(sp).image);
                        } catch (const io_error& e) {
                            throw io_error((dir / sheet_file).string() + ": " + e.what());
                        }
                        write_file(staging / sheet_file, {bytes}, true);
                        return;
                    }
                    write_file(staging / result_file, {info_text}, true);
                } catch (...) {
                    failures[task] = std::current_exception();
                }
            });
            // The first failure in the order above: an image's before a map's,
            // as if the files were made one by one.
            for (const auto& f : failures)
                if (f) std::rethrow_exception(f);
        },
        {overwrite, result_file, "result"}, staged_files::flushed);
}

} // namespace detail

/// Writes a result folder atomically. `info` (an object: plan, estimator,
/// options, version, timings, errors against the truth; null for none) becomes result.json;
/// non-finite numbers in it are written as null, as strict JSON requires.
/// An existing folder is replaced only with `overwrite`, and only if it is a
/// result folder (has result.json) or empty. Every file is flushed to the
/// device, then the folder's names, before the folder replaces the old one,
/// and the parent folder after: after a power cut the target is the old
/// folder or the complete new one.
inline void write_result(const std::filesystem::path& dir, const result_maps& maps,
                         const nlohmann::json& info, const result_images& images = {},
                         bool overwrite = true) {
    detail::write_result_parts(dir,
                               {maps, maps.velocity_sigma_mps, maps.depth_sigma_m,
                                maps.reason.pixels, maps.reason.width, maps.reason.height},
                               info, images, overwrite);
}

/// A result folder read back.
struct result_folder {
    result_maps maps;
    nlohmann::json info;
};

/// Reads a result folder: result.json, the three maps (float32, one common
/// [height, width]), the sigma maps and reason.npy where present, and a check
/// that the three PNGs exist.
inline result_folder read_result(const std::filesystem::path& dir) {
    result_folder r;
    problem_list p((dir / result_file).string(), false);
    const auto doc = parse_meta_text(read_file(dir / result_file), p);
    r.info = *doc;
    if (!r.info.is_object()) p.add("", "the document must be a JSON object");
    auto v = read_npy<float>(dir / "velocity.npy");
    if (v.shape.size() != 2 || v.shape[0] == 0 || v.shape[1] == 0)
        throw io_error((dir / "velocity.npy").string() + ": shape " + format_shape(v.shape) +
                       " is not (height, width)");
    const int height = static_cast<int>(v.shape[0]), width = static_cast<int>(v.shape[1]);
    auto map = [&](auto values) {
        return image_buffer<typename decltype(values)::value_type>(width, height,
                                                                   std::move(values));
    };
    r.maps.velocity_mps = map(std::move(v.data));
    r.maps.depth_m = map(read_npy<float>(dir / "depth.npy", v.shape).data);
    r.maps.amplitude = map(read_npy<float>(dir / "amplitude.npy", v.shape).data);
    // optional: the sigma maps and the reason codes
    if (std::filesystem::exists(dir / "velocity_sigma.npy"))
        r.maps.velocity_sigma_mps = map(read_npy<float>(dir / "velocity_sigma.npy", v.shape).data);
    if (std::filesystem::exists(dir / "depth_sigma.npy"))
        r.maps.depth_sigma_m = map(read_npy<float>(dir / "depth_sigma.npy", v.shape).data);
    if (std::filesystem::exists(dir / "reason.npy"))
        r.maps.reason = map(read_npy<std::uint8_t>(dir / "reason.npy", v.shape).data);
    for (const char* png : {"velocity.png", "depth.png", "amplitude.png"})
        if (!std::filesystem::is_regular_file(dir / png))
            throw io_error((dir / png).string() +
                           ": file not found (a result folder has three PNGs)");
    return r;
}

} // namespace dtof::io
