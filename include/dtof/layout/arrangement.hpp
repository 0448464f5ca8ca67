#pragma once
// How a layout spreads the subframes of a plan over raw planes, pixels,
// sensors and exposure slots: the forward half of a layout that the
// simulator, the capture sequencer and the comparison of designs ask for,
// so that none of them needs to know a layout by its name.
//
// A layout that arranges subframes itself has
//   arrangement arrange(int subframe_count) const
// returning where subframe j (in plan order) goes; it throws layout_error
// for a count it cannot hold. check_arrangement() then proves, on the
// capture_meta built from it, that the layout's own validate() accepts it
// and that its subframe_at() finds every subframe somewhere and only on the
// plane it was placed on (a subframe placed twice, or a cell out of range,
// is refused here, not at reconstruction).
#include <cstddef>
#include <string>
#include <vector>

#include "../core/capture.hpp"
#include "error.hpp"

namespace dtof {

/// An arrangement that contradicts itself or its layout (a subframe placed
/// twice, a cell out of range): a defect of the layout, not of a capture.
struct arrangement_error : layout_error {
    using layout_error::layout_error;
};

/// Where one subframe goes.
struct placement {
    int plane = 0;                     ///< raw plane
    pixel_set pixels = pixel_set::all; ///< which pixels of the plane (checkerboard's parity)
    int sensor = 0;                    ///< which sensor (dual_sensor: 0 or 1)
    /// Exposure slot: subframes of one slot are exposed together, slots one
    /// after another (the capture time is slots x (exposure + spacing)).
    int slot = 0;
    /// Which sensor modulation input of the rig drives this subframe's
    /// reference during its slot: subframes of one slot need distinct inputs.
    int input = 0;
    layout_parameters layout_params{}; ///< the subframe's "layout_parameters"
    friend bool operator==(const placement&, const placement&) = default;
};

struct arrangement {
    std::vector<placement> subframes; ///< index = the plan's subframe index
    layout_parameters layout_params;  ///< the capture's "layout_parameters"

    int planes() const { return 1 + max_of(&placement::plane); }
    int sensors() const { return 1 + max_of(&placement::sensor); }
    int slots() const { return 1 + max_of(&placement::slot); }
    int inputs() const { return 1 + max_of(&placement::input); }

  private:
    int max_of(int placement::*field) const {
        int m = -1;
        for (const auto& p : subframes)
            m = p.*field > m ? p.*field : m;
        return m;
    }
};

/// Whether subframe `s` sits where `p` places it (everything but the slot
/// and the input, which a capture_meta does not record).
inline bool placed_at(const subframe& s, const placement& p) {
    return s.plane == p.plane && s.pixels == p.pixels && s.sensor == p.sensor &&
           s.layout_params == p.layout_params;
}

/// The arrangement's own consistency, before any capture_meta exists: a
/// placement of every subframe, indices in range, every plane used, and
/// distinct inputs within a slot.
inline void check_placements(std::string_view layout, const arrangement& a, int subframe_count) {
    const std::string pre =
        "layout \"" + std::string(layout) + "\": arrange(" + std::to_string(subframe_count) + ") ";
    if (a.subframes.size() != static_cast<std::size_t>(subframe_count))
        throw arrangement_error(pre + "placed " + std::to_string(a.subframes.size()) +
                                " subframes; it must place each of the " +
                                std::to_string(subframe_count) + " exactly once");
    for (std::size_t j = 0; j < a.subframes.size(); ++j) {
        const auto& p = a.subframes[j];
        const std::string who = "subframe " + std::to_string(j);
        if (p.plane < 0 || p.sensor < 0 || p.slot < 0 || p.input < 0)
            throw arrangement_error(pre + "gave " + who +
                                    " a negative plane, sensor, slot or input; each counts from 0");
        for (std::size_t i = 0; i < j; ++i) {
            const auto& q = a.subframes[i];
            if (q.plane == p.plane && q.pixels == p.pixels && q.sensor == p.sensor &&
                q.layout_params == p.layout_params)
                throw arrangement_error(pre + "placed subframes " + std::to_string(i) + " and " +
                                        std::to_string(j) + " on the same samples (plane " +
                                        std::to_string(p.plane) +
                                        "); each subframe needs samples of its own");
            if (q.slot == p.slot && q.input == p.input)
                throw arrangement_error(pre + "drives subframes " + std::to_string(i) + " and " +
                                        std::to_string(j) + " from sensor input " +
                                        std::to_string(p.input) + " in the same exposure slot " +
                                        std::to_string(p.slot) +
                                        "; one input carries one reference at a time");
        }
    }
    std::vector<bool> used(static_cast<std::size_t>(a.planes()), false);
    for (const auto& p : a.subframes)
        used[static_cast<std::size_t>(p.plane)] = true;
    for (std::size_t p = 0; p < used.size(); ++p)
        if (!used[p])
            throw arrangement_error(pre + "leaves raw plane " + std::to_string(p) +
                                    " empty; number the planes 0.." +
                                    std::to_string(a.planes() - 1) + " without gaps");
}

/// Writes the arrangement into `m`: every subframe's plane, pixels, sensor
/// and layout parameters, and the capture's layout parameters (m.subframes
/// must already hold one subframe per placement).
inline void apply_placements(const arrangement& a, capture_meta& m) {
    if (m.subframes.size() != a.subframes.size())
        throw arrangement_error("layout \"" + m.layout + "\": an arrangement of " +
                                std::to_string(a.subframes.size()) + " subframes applied to " +
                                std::to_string(m.subframes.size()));
    for (std::size_t j = 0; j < a.subframes.size(); ++j) {
        auto& s = m.subframes[j];
        const auto& p = a.subframes[j];
        s.plane = p.plane;
        s.pixels = p.pixels;
        s.sensor = p.sensor;
        s.layout_params = p.layout_params;
    }
    m.layout_params = a.layout_params;
}

/// Proves a capture_meta against its layout by probing every raw sample:
/// validate() must accept it, subframe_at() must return only subframes placed
/// on the plane probed, and must find every subframe at least once.
template <class Layout>
void check_arrangement(const Layout& layout, const capture_meta& m) {
    const std::string name(layout.name());
    const int planes = m.plane_count();
    try {
        layout.validate(m, planes);
    } catch (const arrangement_error&) {
        throw;
    } catch (const layout_error& e) {
        throw arrangement_error(
            "layout \"" + name +
            "\": its own validate() rejects the capture it arranged: " + e.what());
    }
    const auto n = m.subframes.size();
    std::vector<std::size_t> hits(n, 0);
    for (int p = 0; p < planes; ++p)
        for (int y = 0; y < m.height; ++y)
            for (int x = 0; x < m.width; ++x) {
                const int j = layout.subframe_at(m, p, x, y);
                if (j == -1) continue;
                if (j < -1 || static_cast<std::size_t>(j) >= n)
                    throw arrangement_error("layout \"" + name + "\": subframe_at(plane " +
                                            std::to_string(p) + ", x " + std::to_string(x) +
                                            ", y " + std::to_string(y) + ") returned " +
                                            std::to_string(j) + ", not a subframe index (0.." +
                                            std::to_string(n - 1) + ") nor -1");
                if (m.subframes[static_cast<std::size_t>(j)].plane != p)
                    throw arrangement_error(
                        "layout \"" + name + "\": subframe_at(plane " + std::to_string(p) +
                        ", ...) returned subframe " + std::to_string(j) +
                        ", which is placed on plane " +
                        std::to_string(m.subframes[static_cast<std::size_t>(j)].plane));
                ++hits[static_cast<std::size_t>(j)];
            }
    for (std::size_t j = 0; j < n; ++j)
        if (hits[j] == 0)
            throw arrangement_error(
                "layout \"" + name + "\": subframe " + std::to_string(j) +
                " is never measured: subframe_at() returns it at no sample of plane " +
                std::to_string(m.subframes[j].plane) + " in a " + std::to_string(m.width) + " x " +
                std::to_string(m.height) +
                " frame (a cell out of range, or another subframe placed on the same samples)");
}

} // namespace dtof
