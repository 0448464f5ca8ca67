#pragma once
// Named scenes for the tools and the demo, in front of a background wall.
// Distances stay inside the 5 m unambiguous range of 30 MHz, and albedos keep
// the pmd19k preset's buckets below the full well.
//  - target:          a tilted, textured 40 x 30 cm plate at 1.2 m approaching at 2 m/s
//  - target_sideways: the plate turned 30 degrees, sliding sideways at 1.5 m/s
//                     (its intersection with each ray moves: a radial speed of
//                     about 0.9 m/s although the motion is lateral)
//  - fan:             a 4-blade fan of 18 cm radius at 0.6 m, 1500 rpm, blades at
//                     a constant angle so the radial speed grows with the radius
//                     (up to about 7 m/s at the tips), like the paper's Figure 7
//  - pellet:          a 6 mm airsoft pellet at 0.4 m flying at the camera at 99 m/s
//                     (the paper's Figure 12) along the ray of pixel (80, 60);
//                     meant for simultaneous subframes: in 4 ms it has passed the camera
//  - pingpong:        a 40 mm ball at 1 m, 8 m/s towards the camera and 2 m/s sideways
//  - box:             a hand-sized box at 0.7 m swinging 5 cm back and forth along
//                     the optical axis at 1.5 Hz (peak speed 0.47 m/s)
//  - wall:            the background alone, static (a calibration target)
//  - plane:           a plain flat plate filling the view, perpendicular to the
//                     optical axis at 1.5 m, static; flat_target() and
//                     make_scene(name, target_settings) set its distance and speed
//  - slanted_edge:    a plain plate (albedo 0.8) filling the left half of the view
//                     at 1 m, perpendicular to the optical axis, whose right edge
//                     is turned 5 degrees from vertical and passes the optical axis
//                     at t = 0; it approaches at 20 m/s and slides right at
//                     3 m/s, in front of a static wall (albedo 0.8) at 2 m: a
//                     velocity step of 20 m/s (a depth step of 1 m) across an
//                     edge that sweeps about 2.5 pixels of a 140-pixel focal length
//                     in 6 ms (slanted_edge() sets the numbers)
// On axis a flat target's range is its distance; along a ray at angle theta to
// the axis the range is distance / cos(theta) and the radial speed
// speed / cos(theta) (the truth maps give both per pixel).
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "../core/constants.hpp"
#include "../core/error.hpp"
#include "scene.hpp"

namespace dtof::sim {

inline std::vector<std::string> scene_names() {
    return {"target", "target_sideways", "fan",         "pellet", "pingpong", "box",
            "wall",   "plane",           "slanted_edge"};
}

/// A plain (albedo `albedo`), unbounded flat plate perpendicular to the
/// optical axis, `distance_m` from the camera at t = 0 (the capture's time
/// origin), moving along the axis at `radial_speed_mps` (towards the camera
/// positive): its distance is distance_m - radial_speed_mps t. Named "plane".
inline scene flat_target(double distance_m, double radial_speed_mps = 0.0, double albedo = 0.6) {
    if (!(distance_m > 0.0) || !std::isfinite(distance_m))
        throw domain_error("flat_target: the distance must be a positive number of metres, got " +
                           std::to_string(distance_m));
    if (!std::isfinite(radial_speed_mps))
        throw domain_error("flat_target: the speed must be a finite number of m/s");
    if (!(albedo > 0.0) || !(albedo <= 1.0))
        throw domain_error("flat_target: the albedo must be in (0, 1], got " +
                           std::to_string(albedo));
    scene s;
    s.name = "plane";
    plate p;
    p.path = trajectory::uniform({0.0, 0.0, distance_m}, {0.0, 0.0, -radial_speed_mps});
    p.albedo = albedo_pattern::plain(albedo);
    s.add("plane", p);
    return s;
}

/// The slanted moving edge: a half-plane plate perpendicular to the optical
/// axis, `distance_m` from the camera at t = 0, whose edge (on its right, the
/// +x side) is turned `slant_rad` from the camera's y axis and passes the
/// optical axis at t = 0. It moves towards the camera at `radial_speed_mps`
/// and sideways (+x) at `lateral_speed_mps`; behind it a static wall at
/// `wall_m`. The edge's image is a straight line slanted by `slant_rad`, so
/// the pixels sample it at every sub-pixel offset (the slanted-edge method of
/// measuring an edge-spread function). Named "slanted_edge".
struct slanted_edge_settings {
    double distance_m = 1.0;
    double radial_speed_mps = 20.0; ///< towards the camera positive
    double lateral_speed_mps = 3.0; ///< along +x
    double slant_rad = 5.0 * pi / 180.0;
    double wall_m = 2.0;
    double albedo = 0.8;
    double wall_albedo = 0.8;
};

inline scene slanted_edge(const slanted_edge_settings& e = {}) {
    if (!(e.distance_m > 0.0) || !std::isfinite(e.distance_m) || !(e.wall_m > e.distance_m) ||
        !std::isfinite(e.wall_m))
        throw domain_error("slanted_edge: the plate must be at a positive distance in front of "
                           "the wall, got plate " +
                           std::to_string(e.distance_m) + " m, wall " + std::to_string(e.wall_m) +
                           " m");
    if (!std::isfinite(e.radial_speed_mps) || !std::isfinite(e.lateral_speed_mps))
        throw domain_error("slanted_edge: the speeds must be finite numbers of m/s");
    if (!(std::fabs(e.slant_rad) < pi / 4))
        throw domain_error("slanted_edge: the slant must be below 45 degrees (a near-vertical "
                           "edge), got " +
                           std::to_string(e.slant_rad) + " rad");
    for (double a : {e.albedo, e.wall_albedo})
        if (!(a > 0.0) || !(a <= 1.0))
            throw domain_error("slanted_edge: albedos must be in (0, 1], got " + std::to_string(a));
    constexpr double half_width = 10.0; // [m]: the plate's left edge is far outside the view
    const double c = std::cos(e.slant_rad), s = std::sin(e.slant_rad);
    plate p;
    p.axes = frame3{{c, s, 0.0}, {-s, c, 0.0}, {0.0, 0.0, 1.0}};
    p.half_width_m = half_width;
    // the centre half a width to the left of the edge, along the plate's u axis
    p.path = trajectory::uniform({-half_width * c, -half_width * s, e.distance_m},
                                 {e.lateral_speed_mps, 0.0, -e.radial_speed_mps});
    p.albedo = albedo_pattern::plain(e.albedo);
    scene sc;
    sc.name = "slanted_edge";
    sc.add("plate", p).add("wall", wall_at(e.wall_m, albedo_pattern::plain(e.wall_albedo)));
    return sc;
}

/// Where a flat target is, for the scenes that are one ("wall", "plane").
struct target_settings {
    std::optional<double> distance_m; ///< unset: the scene's own (wall 2 m, plane 1.5 m)
    std::optional<double> speed_mps;  ///< radial, towards the camera positive; "plane" only
};

inline scene make_scene(std::string_view name);

/// The scene `name` with its flat target placed by `t`: "wall" takes a
/// distance (it is static), "plane" a distance and a speed; any other scene
/// takes neither. Throws dtof::domain_error otherwise.
inline scene make_scene(std::string_view name, const target_settings& t) {
    if (!t.distance_m && !t.speed_mps) return make_scene(name);
    if (name == "plane") return flat_target(t.distance_m.value_or(1.5), t.speed_mps.value_or(0.0));
    if (name == "wall") {
        if (t.speed_mps && *t.speed_mps != 0.0)
            throw domain_error("the scene \"wall\" is static; a moving flat target is the scene "
                               "\"plane\"");
        (void)flat_target(*t.distance_m); // checks the distance
        scene s;
        s.name = "wall";
        s.add("wall", wall_at(*t.distance_m, albedo_pattern::plain(0.6)));
        return s;
    }
    throw domain_error("the scene \"" + std::string(name) +
                       "\" has no flat target to place; a target distance and speed are for "
                       "the scenes \"wall\" and \"plane\"");
}

inline scene make_scene(std::string_view name) {
    scene s;
    s.name = std::string(name);
    const double deg = pi / 180.0;
    if (name == "target") {
        plate p;
        p.path = trajectory::uniform({0.02, 0.0, 1.2}, {0.0, 0.0, -2.0});
        p.axes = tilted_frame(25 * deg, -10 * deg);
        p.half_width_m = 0.20;
        p.half_height_m = 0.15;
        p.albedo = albedo_pattern::checker(0.6, 0.3, 0.05);
        s.add("target", p).add("wall", wall_at(3.0));
    } else if (name == "target_sideways") {
        plate p;
        p.path = trajectory::uniform({-0.05, 0.0, 1.2}, {1.5, 0.0, 0.0});
        p.axes = tilted_frame(30 * deg, 0.0);
        p.half_width_m = 0.20;
        p.half_height_m = 0.15;
        p.albedo = albedo_pattern::checker(0.6, 0.3, 0.05);
        s.add("target", p).add("wall", wall_at(3.0));
    } else if (name == "fan") {
        fan f;
        f.centre = {0.0, 0.0, 0.6};
        f.blades = 4;
        f.hub_radius_m = 0.035;
        f.tip_radius_m = 0.18;
        f.blade_width_rad = 0.9;
        f.pitch_m = 0.0;
        f.slope = -0.25; // dz/dt = slope * rho * omega < 0: the blade faces approach
        f.rpm = 1500.0;
        f.blade_albedo =
            albedo_pattern::plain(0.35); // bright but below the pmd19k full well at 0.6 m
        s.add("fan", f).add("wall", wall_at(2.0));
    } else if (name == "pellet") {
        // along the ray of pixel (80, 60) of a 160 x 120, F = 140 camera
        const vec3 n = normalized(vec3{0.5, 0.5, 140.0});
        sphere b;
        b.radius_m = 0.003;
        b.path = trajectory::uniform(n * 0.4, n * -99.0);
        b.albedo = albedo_pattern::plain(0.15);
        s.add("pellet", b).add("wall", wall_at(2.5));
    } else if (name == "pingpong") {
        sphere b;
        b.radius_m = 0.02;
        b.path = trajectory::uniform({-0.05, 0.02, 1.0}, {2.0, 0.0, -8.0});
        b.albedo = albedo_pattern::plain(0.85);
        s.add("ball", b).add("wall", wall_at(2.5));
    } else if (name == "box") {
        box b;
        b.path = trajectory::oscillating({0.0, 0.0, 0.7}, {0.0, 0.0, 0.05}, 1.5);
        b.axes = tilted_frame(30 * deg, -20 * deg);
        b.half_extent_m = {0.04, 0.06, 0.025};
        b.albedo = albedo_pattern::checker(0.4, 0.2, 0.02);
        s.add("box", b).add("wall", wall_at(2.0));
    } else if (name == "wall") {
        s.add("wall", wall_at(2.0, albedo_pattern::plain(0.6)));
    } else if (name == "plane") {
        return flat_target(1.5);
    } else if (name == "slanted_edge") {
        return slanted_edge();
    } else {
        std::string known;
        for (const auto& n : scene_names())
            known += (known.empty() ? "" : ", ") + n;
        throw domain_error("unknown scene \"" + std::string(name) + "\"; known: " + known);
    }
    return s;
}

} // namespace dtof::sim
