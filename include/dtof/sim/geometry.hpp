#pragma once
// Small 3-vector algebra for the scene geometry. Camera frame: the centre of
// projection at the origin, x to the right (image columns), y down (image
// rows), z along the optical axis into the scene [m].
#include <cmath>

namespace dtof::sim {

struct vec3 {
    double x = 0.0, y = 0.0, z = 0.0;

    constexpr vec3 operator+(const vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
    constexpr vec3 operator-(const vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
    constexpr vec3 operator-() const { return {-x, -y, -z}; }
    constexpr vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
    constexpr vec3 operator/(double s) const { return {x / s, y / s, z / s}; }
    constexpr vec3& operator+=(const vec3& o) {
        x += o.x;
        y += o.y;
        z += o.z;
        return *this;
    }
    friend constexpr vec3 operator*(double s, const vec3& v) { return v * s; }
    friend constexpr bool operator==(const vec3&, const vec3&) = default;
};

constexpr double dot(const vec3& a, const vec3& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr vec3 cross(const vec3& a, const vec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const vec3& a) {
    return std::sqrt(dot(a, a));
}
inline vec3 normalized(const vec3& a) {
    return a / norm(a);
}

/// An orthonormal frame: three unit axes (the columns of a rotation).
struct frame3 {
    vec3 u{1, 0, 0}, v{0, 1, 0}, w{0, 0, 1};

    /// Coordinates of a camera-frame vector in this frame.
    constexpr vec3 to_local(const vec3& p) const { return {dot(u, p), dot(v, p), dot(w, p)}; }
    /// The camera-frame vector of local coordinates.
    constexpr vec3 to_camera(const vec3& l) const { return u * l.x + v * l.y + w * l.z; }
};

/// The frame obtained by rotating the camera axes by `yaw` about y, then
/// `pitch` about x [rad]: a plate turned left/right and tipped up/down.
inline frame3 tilted_frame(double yaw_rad, double pitch_rad) {
    const double cy = std::cos(yaw_rad), sy = std::sin(yaw_rad);
    const double cp = std::cos(pitch_rad), sp = std::sin(pitch_rad);
    // R = R_y(yaw) R_x(pitch); the columns are the rotated axes.
    const vec3 u{cy, 0.0, -sy};
    const vec3 v{sy * sp, cp, cy * sp};
    const vec3 w{sy * cp, -sp, cy * cp};
    return {u, v, w};
}

} // namespace dtof::sim
