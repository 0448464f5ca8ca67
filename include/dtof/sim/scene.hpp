#pragma once
// A scene: analytic objects, each on its own trajectory, usually in front of
// a static background wall. The nearest surface along a ray at time t is what
// a pixel sees (no shadows: the source is at or next to the camera).
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "objects.hpp"

namespace dtof::sim {

using shape = std::variant<plate, sphere, box, fan>;

struct scene_object {
    std::string name;
    sim::shape shape;
};

/// The nearest surface along a ray, and which object and face it belongs to.
struct scene_hit {
    surface_hit hit;
    int object = -1;
    /// Object and face in one number: rays of one pixel that agree on it saw
    /// one smooth surface (the pixel is not mixed).
    int surface_id() const { return object * 256 + hit.surface; }
};

struct scene {
    std::string name;
    std::vector<scene_object> objects;

    scene& add(std::string object_name, sim::shape s) {
        objects.push_back({std::move(object_name), std::move(s)});
        return *this;
    }

    /// The nearest hit along the unit ray n from the camera centre at time t.
    std::optional<scene_hit> trace(const vec3& n, double t) const {
        std::optional<scene_hit> best;
        for (std::size_t i = 0; i < objects.size(); ++i) {
            const auto h =
                std::visit([&](const auto& o) { return o.intersect(n, t); }, objects[i].shape);
            if (h && (!best || h->range_m < best->hit.range_m))
                best = scene_hit{*h, static_cast<int>(i)};
        }
        return best;
    }
};

/// A wall facing the camera at distance z [m] (the usual background).
inline plate wall_at(double z_m, albedo_pattern albedo = albedo_pattern::plain(0.5)) {
    plate p;
    p.path = trajectory::fixed({0.0, 0.0, z_m});
    p.albedo = albedo;
    return p;
}

} // namespace dtof::sim
