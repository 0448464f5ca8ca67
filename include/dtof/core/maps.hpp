#pragma once
// The per-pixel maps of a scene or of a reconstruction: velocity, depth and
// amplitude, each an image_buffer<float> [height][width]. The simulator's
// truth, a capture folder's truth files, a result folder's maps and the
// comparison's truth are all this one type.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "view.hpp"

namespace dtof {

/// Velocity [m/s, towards the camera positive], depth [m, at
/// reference_time_s] and amplitude (electrons, or electrons per second for a
/// reconstruction); NaN where there is no surface or the pixel is invalid. An
/// empty buffer means that map is absent; the maps present share one size.
struct velocity_depth_maps {
    image_buffer<float> velocity_mps;
    image_buffer<float> depth_m;
    image_buffer<float> amplitude;

    /// The first map present (velocity, depth, amplitude), or nullptr.
    const image_buffer<float>* first() const {
        for (const auto* m : {&velocity_mps, &depth_m, &amplitude})
            if (!m->empty()) return m;
        return nullptr;
    }
    /// The size of the maps present; 0 x 0 when none is.
    int width() const { return first() ? first()->width : 0; }
    int height() const { return first() ? first()->height : 0; }
    std::size_t pixels() const { return first() ? first()->pixel_count() : 0; }
    /// No map present.
    bool empty() const { return first() == nullptr; }
};

/// The ground truth of a capture (the simulator's, or a measured reference):
/// the maps at the capture's reference time, NaN where the pixel meets no
/// surface or several (a mixed pixel at an edge); and `unsteady`, 1 where the
/// pixel sees different surfaces during the capture (an edge crosses it
/// between the subframes' starts), 0 elsewhere. An unsteady pixel's maps hold
/// the surface it sees at the reference time, which its subframes do not all
/// measure, so its errors are reported apart. An empty `unsteady` means not
/// known: every pixel counts as steady.
struct scene_truth : velocity_depth_maps {
    image_buffer<std::uint8_t> unsteady;
    /// Which object each pixel sees at the reference time: k for objects[k -
    /// 1], 0 for none (or a mixed pixel); empty with `objects` when unknown.
    image_buffer<std::uint8_t> object;
    std::vector<std::string> objects; ///< the objects' names

    bool is_unsteady(std::size_t i) const { return !unsteady.empty() && unsteady.pixels[i] != 0; }
};

} // namespace dtof
