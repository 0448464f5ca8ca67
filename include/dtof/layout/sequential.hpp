#pragma once
// Sequential layout: each subframe is a whole raw plane of its own, captured
// one after another on one sensor. Demultiplexing is the identity.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>

#include "arrangement.hpp"
#include "checks.hpp"
#include "concept.hpp"

namespace dtof {

struct sequential {
    static constexpr std::string_view name = "sequential";

    int subframe_at(const capture_meta& m, int plane, int /*x*/, int /*y*/) const {
        return layout_checks::subframe_of_plane(m, plane);
    }

    std::array<double, 2> scene_position(const capture_meta&, int, int x, int y) const {
        return {static_cast<double>(x), static_cast<double>(y)};
    }

    void validate(const capture_meta& m, int plane_count) const {
        layout_checks::frame_and_planes(name, m, plane_count);
        layout_checks::one_plane_per_subframe(name, m, false);
        layout_checks::no_parameters(name, m);
    }

    /// Subframe j on plane j, exposed in slot j.
    arrangement arrange(int n) const {
        arrangement a;
        for (int j = 0; j < n; ++j)
            a.subframes.push_back({.plane = j, .slot = j});
        return a;
    }

    int identity_plane(const capture_meta& m, int subframe) const {
        layout_checks::subframe_index(name, m, subframe);
        return m.subframes[static_cast<std::size_t>(subframe)].plane;
    }

    void demultiplex_mask(const capture_meta& m, const plane_stack<std::uint8_t>& masks,
                          int subframe, image_view<std::uint8_t> out) const {
        layout_checks::mask_shape(name, m, masks, subframe, out);
        const auto in = masks.view(m.subframes[static_cast<std::size_t>(subframe)].plane);
        for (int y = 0; y < m.height; ++y) {
            const std::uint8_t* __restrict from = in.row(y);
            std::uint8_t* __restrict to = out.row(y);
            for (int x = 0, w = m.width; x < w; ++x)
                to[x] = from[x] ? 1 : 0;
        }
    }

    /// Copies the plane; non-finite samples are marked invalid (NaN).
    void demultiplex(const capture_meta& m, const raw_planes& raw, int subframe,
                     image_view<float> out, image_view<std::uint8_t> valid) const {
        const auto& s = layout_checks::demultiplex_checks(*this, m, raw, subframe, out, valid);
        const auto in = layout_checks::plane_view(raw, s.plane);
        for (int y = 0; y < m.height; ++y)
            for (int x = 0; x < m.width; ++x) {
                const float v = in(x, y);
                const bool ok = std::isfinite(v);
                out(x, y) = ok ? v : std::numeric_limits<float>::quiet_NaN();
                valid(x, y) = ok ? 1 : 0;
            }
    }
};

static_assert(sensor_layout<sequential>);

} // namespace dtof
