#pragma once
// Scene objects with analytic geometry and motion. Each answers, for a ray
// from the camera centre along the unit direction n and at time t, where the
// ray meets it (range s along the ray [m]) and how fast that range changes
// with the pixel held fixed (ds/dt [m/s]). That rate is what time of flight
// sees: the modulation envelope is delayed by the path to whatever surface
// the pixel looks at, so a surface sliding in its own plane shows no Doppler
// shift while a surface whose intersection with the ray moves does.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "../core/constants.hpp"
#include "albedo.hpp"
#include "geometry.hpp"
#include "trajectory.hpp"

namespace dtof::sim {

/// Where a ray meets a surface.
struct surface_hit {
    double range_m = 0.0;        ///< s: distance from the camera centre along the ray [m]
    double range_rate_mps = 0.0; ///< ds/dt with the ray fixed [m/s]; negative approaching
    vec3 normal{};               ///< unit surface normal (either side)
    double albedo = 0.0;         ///< reflectance at the hit point
    int surface = 0;             ///< which face / blade of the object, for edge detection
};

inline constexpr double infinite_extent = std::numeric_limits<double>::infinity();

/// A flat rectangle (a target plate), or an unbounded plane (a wall) with
/// infinite half sizes. Its centre follows `path`; its orientation is fixed:
/// `axes.u` and `axes.v` span it, `axes.w` is its normal.
struct plate {
    trajectory path{};
    frame3 axes{};
    double half_width_m = infinite_extent;  ///< along axes.u
    double half_height_m = infinite_extent; ///< along axes.v
    albedo_pattern albedo{};

    std::optional<surface_hit> intersect(const vec3& n, double t) const {
        const vec3 c = path.position(t);
        const double nn = dot(axes.w, n);
        if (std::fabs(nn) < 1e-12) return std::nullopt;
        const double s = dot(axes.w, c) / nn;
        if (!(s > 0.0)) return std::nullopt;
        const vec3 local = axes.to_local(n * s - c);
        if (std::fabs(local.x) > half_width_m || std::fabs(local.y) > half_height_m)
            return std::nullopt;
        // The plane w.(P - c(t)) = 0 along the fixed ray: s(t) = w.c(t) / w.n.
        const double rate = dot(axes.w, path.rate(t)) / nn;
        return surface_hit{s, rate, axes.w, albedo.at(local.x, local.y), 0};
    }
};

/// A ball (an airsoft pellet, a ping-pong ball) of radius `radius_m`.
struct sphere {
    trajectory path{};
    double radius_m = 0.02;
    albedo_pattern albedo{};

    std::optional<surface_hit> intersect(const vec3& n, double t) const {
        const vec3 c = path.position(t);
        const vec3 cr = path.rate(t);
        const double b = dot(n, c);
        const double disc = b * b - dot(c, c) + radius_m * radius_m;
        if (!(disc > 0.0)) return std::nullopt;
        const double root = std::sqrt(disc);
        const double s = b - root;
        if (!(s > 0.0)) return std::nullopt;
        // s = n.c - sqrt((n.c)^2 - |c|^2 + R^2), differentiated in t.
        const double b_rate = dot(n, cr);
        const double rate = b_rate - (b * b_rate - dot(c, cr)) / root;
        const vec3 normal = (n * s - c) / radius_m;
        // texture by longitude / latitude, in metres on the surface
        const double lon = std::atan2(normal.x, -normal.z) * radius_m;
        const double lat = std::asin(std::clamp(normal.y, -1.0, 1.0)) * radius_m;
        return surface_hit{s, rate, normal, albedo.at(lon, lat), 0};
    }
};

/// A box of half extents (hx, hy, hz) along its fixed axes, centre on `path`.
struct box {
    trajectory path{};
    frame3 axes{};
    vec3 half_extent_m{0.05, 0.08, 0.03};
    albedo_pattern albedo{};

    std::optional<surface_hit> intersect(const vec3& n, double t) const {
        const vec3 c = path.position(t);
        const vec3 o = axes.to_local(-c); // the camera centre in box coordinates
        const vec3 d = axes.to_local(n);
        const double oc[3] = {o.x, o.y, o.z}, dc[3] = {d.x, d.y, d.z};
        const double h[3] = {half_extent_m.x, half_extent_m.y, half_extent_m.z};
        double enter = -infinite_extent, leave = infinite_extent;
        int face_axis = -1;
        double face_sign = 0.0;
        for (int a = 0; a < 3; ++a) {
            if (std::fabs(dc[a]) < 1e-15) {
                if (std::fabs(oc[a]) > h[a]) return std::nullopt;
                continue;
            }
            double t0 = (-h[a] - oc[a]) / dc[a], t1 = (h[a] - oc[a]) / dc[a];
            double sign = -1.0; // entering through the -h face
            if (t0 > t1) {
                std::swap(t0, t1);
                sign = 1.0;
            }
            if (t0 > enter) {
                enter = t0;
                face_axis = a;
                face_sign = sign;
            }
            leave = std::min(leave, t1);
        }
        if (face_axis < 0 || !(enter > 0.0) || enter > leave) return std::nullopt;
        const vec3 axis = face_axis == 0 ? axes.u : face_axis == 1 ? axes.v : axes.w;
        const vec3 normal = axis * face_sign;
        // The entered face's plane moves with the centre: s(t) = (N.c(t) + h) / N.n.
        const double rate = dot(normal, path.rate(t)) / dot(normal, n);
        const vec3 local = axes.to_local(n * enter - c);
        const double lc[3] = {local.x, local.y, local.z};
        const double tu = lc[(face_axis + 1) % 3], tv = lc[(face_axis + 2) % 3];
        const int surface = 2 * face_axis + (face_sign > 0 ? 1 : 0);
        return surface_hit{enter, rate, normal, albedo.at(tu, tv), surface};
    }
};

/// A fan facing the camera: a static hub disc and `blades` blades turning at
/// `rpm` about an axis parallel to the optical axis through (centre.x, centre.y).
/// A blade occupies the angles phi in [0, blade_width_rad) behind its leading
/// edge, and its surface is
///     z = centre.z + lead(rho) (phi - blade_width_rad / 2),
///     lead(rho) = pitch_m / (2 pi) + slope rho,
/// so held at fixed (rho, theta) it moves along the axis at dz/dt = lead(rho) omega.
/// A constant pitch (a helicoid, slope = 0) moves every radius at the same
/// axial speed pitch * rpm / 60; a constant blade angle (slope = tan of the
/// angle, pitch = 0) makes the speed grow with the radius, which is what a
/// frontal view of a real fan shows (the paper's Figure 7).
struct fan {
    vec3 centre{0.0, 0.0, 1.0}; ///< hub centre [m]; the blades' mid-depth plane is z = centre.z
    int blades = 4;
    double hub_radius_m = 0.03;
    double tip_radius_m = 0.15;
    double blade_width_rad = 0.9;
    double pitch_m = 0.0;   ///< axial advance per turn of the helicoid part [m]
    double slope = -0.3;    ///< dz per metre of arc (tan of the blade angle)
    double rpm = 1200.0;    ///< positive: theta increases (x towards y: clockwise in the image)
    double phase_rad = 0.0; ///< leading edge of blade 0 at t = 0
    albedo_pattern blade_albedo = albedo_pattern::plain(0.7);
    albedo_pattern hub_albedo = albedo_pattern::plain(0.3);

    double omega_rad_s() const { return two_pi * rpm / 60.0; }
    double lead(double rho) const { return pitch_m / two_pi + slope * rho; }
    double blade_spacing_rad() const { return two_pi / static_cast<double>(blades); }

    /// Angle behind the nearest leading edge, in [0, spacing).
    double angle_behind_edge(double theta, double t) const {
        const double spacing = blade_spacing_rad();
        const double behind = phase_rad + omega_rad_s() * t - theta;
        double phi = std::fmod(behind, spacing);
        if (phi < 0) phi += spacing;
        return phi;
    }

    std::optional<surface_hit> intersect(const vec3& n, double t) const {
        if (!(n.z > 0.0)) return std::nullopt;
        std::optional<surface_hit> best;
        // The hub: a disc facing the camera at the blades' front.
        const double z_hub = centre.z - std::fabs(lead(hub_radius_m)) * 0.5 * blade_width_rad;
        {
            const double s = z_hub / n.z;
            const double X = s * n.x - centre.x, Y = s * n.y - centre.y;
            if (s > 0 && std::hypot(X, Y) <= hub_radius_m)
                best = surface_hit{s, 0.0, vec3{0, 0, -1}, hub_albedo.at(X, Y), 0};
        }
        // The blades: fixed-point iteration on s n_z = z(rho(s), theta(s)); one
        // step is exact when the axis is the optical axis, and it contracts fast
        // otherwise because the blades are thin compared with their distance.
        double s = centre.z / n.z;
        for (int it = 0; it < 40; ++it) {
            const double X = s * n.x - centre.x, Y = s * n.y - centre.y;
            const double rho = std::hypot(X, Y);
            const double phi = angle_behind_edge(std::atan2(Y, X), t);
            const double z = centre.z + lead(rho) * (phi - 0.5 * blade_width_rad);
            const double next = z / n.z;
            const bool done = std::fabs(next - s) <= 1e-13 * s;
            s = next;
            if (done) break;
        }
        const double X = s * n.x - centre.x, Y = s * n.y - centre.y;
        const double rho = std::hypot(X, Y);
        const double phi = angle_behind_edge(std::atan2(Y, X), t);
        const bool on_blade =
            rho >= hub_radius_m && rho <= tip_radius_m && phi < blade_width_rad && s > 0;
        if (on_blade && (!best || s < best->range_m)) {
            // G(s, t) = s n_z - z_c - lead(rho(s)) (phi(s, t) - w/2) = 0, so
            // ds/dt = -G_t / G_s with G_t = -lead omega.
            const double omega = omega_rad_s();
            const double phic = phi - 0.5 * blade_width_rad;
            const double rho_s = (X * n.x + Y * n.y) / rho;
            const double theta_s = (X * n.y - Y * n.x) / (rho * rho);
            const double G_s = n.z - slope * rho_s * phic + lead(rho) * theta_s;
            const double rate = lead(rho) * omega / G_s;
            // normal: gradient of Z - z_c - lead(rho) phic(theta)
            const double dphi_dX = Y / (rho * rho), dphi_dY = -X / (rho * rho);
            const vec3 grad{-slope * phic * X / rho - lead(rho) * dphi_dX,
                            -slope * phic * Y / rho - lead(rho) * dphi_dY, 1.0};
            const double theta = std::atan2(Y, X);
            const long index = static_cast<long>(
                std::floor((phase_rad + omega * t - theta) / blade_spacing_rad()));
            const int which = static_cast<int>(((index % blades) + blades) % blades);
            best =
                surface_hit{s, rate, normalized(grad), blade_albedo.at(rho, rho * phi), 1 + which};
        }
        return best;
    }
};

} // namespace dtof::sim
