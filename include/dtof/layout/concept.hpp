#pragma once
// What a sensor layout is: which raw plane and which pixels carry which
// subframe, where each raw sample looks in the scene, and how a
// full-resolution image of one subframe is recovered on the sensor-0 grid.
//
// Simulator side (forward):
//   int subframe_at(meta, plane, x, y)       index into meta.subframes of the
//                                            subframe raw sample (plane, x, y)
//                                            carries, -1 if none
//   std::array<double, 2> scene_position(meta, subframe, x, y)
//                                            sensor-0 pixel coordinates that raw
//                                            sample (x, y) of that subframe sees
// Reconstruction side (inverse):
//   void validate(meta, plane_count)         throws layout_error if the capture
//                                            does not fit, before any pixel is read
//   void demultiplex(meta, raw, subframe, out, valid)
//                                            out: width x height image of the
//                                            subframe on the sensor-0 grid [electrons];
//                                            valid: 1 where recovered, 0 (and out NaN)
//                                            where it cannot be
//   static constexpr std::string_view name   the "layout" value in meta.json
// Optional:
//   void demultiplex(meta, raw, subframe, out, valid, noise_scale)
//                                            the same, and per output pixel the
//                                            noise variance relative to one raw
//                                            sample's (interpolation lowers it);
//                                            without it any_layout reports 1
//   arrangement arrange(int subframe_count)  where each subframe of a plan goes:
//                                            plane, pixels, sensor, exposure slot,
//                                            modulation input, layout parameters
//                                            (arrangement.hpp); what the simulator,
//                                            the sequencer and compare_layouts use.
//                                            Without it a capture_meta is built by hand.
//   void demultiplex_mask(meta, masks, subframe, out)
//                                            out(x, y) = 1 where any raw sample the
//                                            subframe's value at (x, y) is made of is
//                                            flagged in `masks` (saturation); without it
//                                            any_layout demultiplexes 0/1 as numbers
//                                            and flags every non-zero result
//   int identity_plane(meta, subframe)       the raw plane that IS the subframe's
//                                            image on the sensor-0 grid (non-finite
//                                            samples invalid, noise scale 1), or -1;
//                                            lets a reconstruction read it in place
#include <array>
#include <concepts>
#include <cstdint>
#include <string_view>

#include "../core/capture.hpp"
#include "../core/view.hpp"
#include "error.hpp"

namespace dtof {

template <class L>
concept sensor_layout = requires(const L& layout, const capture_meta& meta, const raw_planes& raw,
                                 int plane, int subframe, int x, int y, image_view<float> out,
                                 image_view<std::uint8_t> valid) {
    { L::name } -> std::convertible_to<std::string_view>;
    { layout.subframe_at(meta, plane, x, y) } -> std::same_as<int>;
    { layout.scene_position(meta, subframe, x, y) } -> std::same_as<std::array<double, 2>>;
    layout.validate(meta, plane);
    layout.demultiplex(meta, raw, subframe, out, valid);
};

} // namespace dtof
