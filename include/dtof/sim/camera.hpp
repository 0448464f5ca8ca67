#pragma once
// The simulated camera: pinhole intrinsics in pixels (model.md, "3D
// velocity"), the resolution, and where the light source sits. Pixel (u, v)
// looks along n = (u - c_x, v - c_y, F) / |.|; pixel centres are at integer
// coordinates.
#include "../core/capture.hpp"
#include "geometry.hpp"

namespace dtof::sim {

struct camera_model {
    int width = 160;
    int height = 120;
    pinhole intrinsics{140.0, 79.5, 59.5};
    /// Light source position in the camera frame [m]; zero is co-located.
    vec3 source{};

    /// Unit ray direction through sensor-0 pixel coordinates (u, v).
    vec3 ray(double u, double v) const {
        return normalized(vec3{u - intrinsics.cx, v - intrinsics.cy, intrinsics.focal_px});
    }
    bool colocated() const { return source == vec3{}; }
};

/// Optical path camera -> P -> ... -> source and its rate, for a point at range
/// s along the unit ray n moving so that ds/dt = s_rate:
///     L = s + |s n - S|,   L' = s_rate (1 + n.(P - S) / |P - S|).
struct optical_path {
    double length_m = 0.0;
    double rate_mps = 0.0;
    double source_distance_m = 0.0; ///< |P - S|, for the fall-off
};

inline optical_path path_of(const camera_model& cam, const vec3& n, double s, double s_rate) {
    if (cam.colocated()) return {2.0 * s, 2.0 * s_rate, s};
    const vec3 to_point = n * s - cam.source;
    const double d = norm(to_point);
    return {s + d, s_rate * (1.0 + dot(n, to_point) / d), d};
}

} // namespace dtof::sim
