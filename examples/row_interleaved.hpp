#pragma once
// A sensor layout defined outside the library: even rows of a plane measure
// one subframe, odd rows another ("pixels": "even" / "odd" name the row
// parity here). A missing row is the mean of the rows above and below.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include <dtof/layout/concept.hpp>

struct row_interleaved {
    static constexpr std::string_view name = "row_interleaved";

    static int parity(dtof::pixel_set p) { return p == dtof::pixel_set::odd ? 1 : 0; }

    int subframe_at(const dtof::capture_meta& m, int plane, int, int y) const {
        for (std::size_t j = 0; j < m.subframes.size(); ++j)
            if (m.subframes[j].plane == plane && parity(m.subframes[j].pixels) == y % 2)
                return int(j);
        return -1;
    }
    std::array<double, 2> scene_position(const dtof::capture_meta&, int, int x, int y) const {
        return {double(x), double(y)};
    }
    void validate(const dtof::capture_meta& m, int plane_count) const {
        if (m.width <= 0 || m.height < 2)
            throw dtof::layout_error("row_interleaved: need at least 2 rows");
        for (std::size_t j = 0; j < m.subframes.size(); ++j) {
            const auto& s = m.subframes[j];
            if (s.plane < 0 || s.plane >= plane_count)
                throw dtof::layout_error("row_interleaved: subframe " + std::to_string(j) +
                                         " reads plane " + std::to_string(s.plane) + " of " +
                                         std::to_string(plane_count));
            if (s.pixels == dtof::pixel_set::all)
                throw dtof::layout_error("row_interleaved: subframe " + std::to_string(j) +
                                         " needs \"pixels\": \"even\" or \"odd\" (its rows)");
            for (std::size_t i = 0; i < j; ++i)
                if (m.subframes[i].plane == s.plane && m.subframes[i].pixels == s.pixels)
                    throw dtof::layout_error("row_interleaved: subframes " + std::to_string(i) +
                                             " and " + std::to_string(j) + " claim the same rows");
        }
    }
    void demultiplex(const dtof::capture_meta& m, const dtof::raw_planes& raw, int subframe,
                     dtof::image_view<float> out, dtof::image_view<std::uint8_t> valid) const {
        validate(m, raw.planes);
        dtof::require_size(out, m.width, m.height, "row_interleaved output");
        dtof::require_size(valid, m.width, m.height, "row_interleaved mask");
        const auto& s = m.subframes.at(std::size_t(subframe));
        const float* plane = raw.plane(s.plane);
        auto at = [&](int x, int y) { return plane[std::size_t(y) * m.width + x]; };
        for (int y = 0; y < m.height; ++y)
            for (int x = 0; x < m.width; ++x) {
                float v;
                if (y % 2 == parity(s.pixels))
                    v = at(x, y); // measured
                else if (y == 0 || y == m.height - 1)
                    v = at(x, y == 0 ? 1 : y - 1); // border: the one measured neighbour
                else
                    v = 0.5f * (at(x, y - 1) + at(x, y + 1));
                out(x, y) = std::isfinite(v) ? v : std::numeric_limits<float>::quiet_NaN();
                valid(x, y) = std::isfinite(v) ? 1 : 0;
            }
    }
};

static_assert(dtof::sensor_layout<row_interleaved>);
