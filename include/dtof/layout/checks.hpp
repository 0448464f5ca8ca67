#pragma once
// Checks every layout shares: the capture's size, each subframe's plane index,
// the raw planes' shape and the output views. Each throws layout_error naming
// the layout, the subframe or key, the value found and what was expected.
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

#include "../core/capture.hpp"
#include "../core/view.hpp"
#include "error.hpp"

namespace dtof::layout_checks {

inline std::string prefix(std::string_view layout) {
    return "layout \"" + std::string(layout) + "\": ";
}

inline const char* pixels_name(pixel_set p) {
    switch (p) {
    case pixel_set::all:
        return "all";
    case pixel_set::even:
        return "even";
    case pixel_set::odd:
        return "odd";
    }
    return "?";
}

/// Size, at least one subframe, and every subframe's plane within [0, plane_count).
inline void frame_and_planes(std::string_view layout, const capture_meta& m, int plane_count) {
    if (m.width <= 0 || m.height <= 0)
        throw layout_error(prefix(layout) + "capture size " + std::to_string(m.width) + " x " +
                           std::to_string(m.height) +
                           " must be positive (keys \"width\", \"height\")");
    if (m.subframes.empty())
        throw layout_error(prefix(layout) + "the capture has no subframes (key \"subframes\")");
    if (plane_count <= 0)
        throw layout_error(prefix(layout) + "the capture has no raw planes (" +
                           std::to_string(plane_count) + ")");
    for (std::size_t j = 0; j < m.subframes.size(); ++j) {
        const int p = m.subframes[j].plane;
        if (p < 0 || p >= plane_count)
            throw layout_error(prefix(layout) + "subframe " + std::to_string(j) +
                               " reads \"plane\": " + std::to_string(p) + " but the raw data has " +
                               std::to_string(plane_count) + " planes (0.." +
                               std::to_string(plane_count - 1) + ")");
        if (m.subframes[j].sensor != 0 && m.subframes[j].sensor != 1)
            throw layout_error(prefix(layout) + "subframe " + std::to_string(j) +
                               " has \"sensor\": " + std::to_string(m.subframes[j].sensor) +
                               "; expected 0 or 1");
    }
}

/// Every subframe measures all pixels of a plane of its own, on sensor 0 unless
/// `allow_sensor1`.
inline void one_plane_per_subframe(std::string_view layout, const capture_meta& m,
                                   bool allow_sensor1) {
    for (std::size_t j = 0; j < m.subframes.size(); ++j) {
        const auto& s = m.subframes[j];
        if (s.pixels != pixel_set::all)
            throw layout_error(prefix(layout) + "subframe " + std::to_string(j) +
                               " has \"pixels\": \"" + pixels_name(s.pixels) +
                               "\"; this layout measures all pixels of a plane " +
                               "(\"even\"/\"odd\" belong to the checkerboard layout)");
        if (!allow_sensor1 && s.sensor != 0)
            throw layout_error(prefix(layout) + "subframe " + std::to_string(j) +
                               " has \"sensor\": " + std::to_string(s.sensor) +
                               "; only the dual_sensor layout has a sensor 1");
    }
    std::unordered_map<int, std::size_t> first;
    for (std::size_t j = 0; j < m.subframes.size(); ++j) {
        auto [it, fresh] = first.try_emplace(m.subframes[j].plane, j);
        if (!fresh)
            throw layout_error(prefix(layout) + "subframes " + std::to_string(it->second) +
                               " and " + std::to_string(j) + " both claim all samples of plane " +
                               std::to_string(m.subframes[j].plane));
    }
}

/// The layout takes no layout parameters (the built-in ones): any key in the
/// capture's or a subframe's "layout_parameters" is refused by name.
inline void no_parameters(std::string_view layout, const capture_meta& m) {
    if (!m.layout_params.empty())
        throw layout_error(prefix(layout) +
                           "takes no layout parameters, but the capture's "
                           "\"layout_parameters\" has \"" +
                           m.layout_params.items().begin()->first + "\"");
    for (std::size_t j = 0; j < m.subframes.size(); ++j)
        if (!m.subframes[j].layout_params.empty())
            throw layout_error(prefix(layout) + "takes no layout parameters, but subframes[" +
                               std::to_string(j) + "].layout_parameters has \"" +
                               m.subframes[j].layout_params.items().begin()->first + "\"");
}

/// The mask planes have the capture's size and hold every subframe's plane.
inline void mask_shape(std::string_view layout, const capture_meta& m,
                       const plane_stack<std::uint8_t>& masks, int subframe,
                       const image_view<std::uint8_t>& out) {
    if (masks.width != m.width || masks.height != m.height ||
        masks.pixels.size() != static_cast<std::size_t>(masks.planes) * masks.plane_size())
        throw layout_error(prefix(layout) + "mask planes of " + std::to_string(masks.width) +
                           " x " + std::to_string(masks.height) + " x " +
                           std::to_string(masks.planes) + " do not fit the " +
                           std::to_string(m.width) + " x " + std::to_string(m.height) + " capture");
    if (subframe < 0 || static_cast<std::size_t>(subframe) >= m.subframes.size() ||
        m.subframes[static_cast<std::size_t>(subframe)].plane >= masks.planes)
        throw layout_error(prefix(layout) + "subframe index " + std::to_string(subframe) +
                           " has no mask plane");
    require_size(out, m.width, m.height, prefix(layout) + "demultiplexed mask");
}

inline void subframe_index(std::string_view layout, const capture_meta& m, int subframe) {
    if (subframe < 0 || static_cast<std::size_t>(subframe) >= m.subframes.size())
        throw layout_error(prefix(layout) + "subframe index " + std::to_string(subframe) +
                           " is outside the capture's " + std::to_string(m.subframes.size()) +
                           " subframes");
}

/// The raw planes have the capture's size and hold planes x height x width values.
inline void raw_shape(std::string_view layout, const capture_meta& m, const raw_planes& raw) {
    if (raw.width != m.width || raw.height != m.height)
        throw layout_error(prefix(layout) + "raw planes are " + std::to_string(raw.width) + " x " +
                           std::to_string(raw.height) + " but meta.json says " +
                           std::to_string(m.width) + " x " + std::to_string(m.height));
    const std::size_t expected = static_cast<std::size_t>(raw.planes < 0 ? 0 : raw.planes) *
                                 static_cast<std::size_t>(raw.height) *
                                 static_cast<std::size_t>(raw.width);
    if (raw.pixels.size() != expected)
        throw layout_error(prefix(layout) + "raw planes hold " + std::to_string(raw.pixels.size()) +
                           " values; " + std::to_string(raw.planes) + " planes of " +
                           std::to_string(raw.width) + " x " + std::to_string(raw.height) +
                           " need " + std::to_string(expected));
}

inline void outputs(std::string_view layout, const capture_meta& m, const image_view<float>& out,
                    const image_view<std::uint8_t>& valid) {
    require_size(out, m.width, m.height, prefix(layout) + "demultiplex output");
    require_size(valid, m.width, m.height, prefix(layout) + "demultiplex validity mask");
}

/// A read-only view of one raw plane.
inline image_view<const float> plane_view(const raw_planes& raw, int plane) {
    return raw.view(plane);
}

/// The subframe whose samples fill all of `plane`, or -1 (layouts with one
/// subframe per plane).
inline int subframe_of_plane(const capture_meta& m, int plane) {
    for (std::size_t j = 0; j < m.subframes.size(); ++j)
        if (m.subframes[j].plane == plane) return static_cast<int>(j);
    return -1;
}

/// What every demultiplex checks first (the raw planes, the layout's own
/// validation, the subframe index, the output sizes); returns the subframe.
template <class Layout>
const dtof::subframe&
demultiplex_checks(const Layout& layout, const capture_meta& m, const raw_planes& raw, int subframe,
                   const image_view<float>& out, const image_view<std::uint8_t>& valid) {
    raw_shape(Layout::name, m, raw);
    layout.validate(m, raw.planes);
    subframe_index(Layout::name, m, subframe);
    outputs(Layout::name, m, out, valid);
    return m.subframes[static_cast<std::size_t>(subframe)];
}

} // namespace dtof::layout_checks
