#pragma once
// Subframe plans and how the simulator lays them out in time and on the
// sensor(s), producing the capture_meta that the renderer fills.
//
// Plans (psi is the sensor reference's programmable phase):
//  - three:      heterodyne psi = 0, homodyne psi = 0, homodyne psi = pi/2
//                (the paper's; velocity from h/m, depth from the homodyne pair)
//  - quadrature: heterodyne psi = 0, homodyne psi = 0, heterodyne psi = pi/2,
//                homodyne psi = pi/2 (velocity at full amplitude for every depth)
//
// Timing: the subframes are grouped into exposure slots; slot i starts at
// first_start_s + i * spacing_s. The signal generator runs continuously from
// t = 0, so a heterodyne exposure starting at t_j sees the beat phase
// 2 pi (f_h - f_g) t_j; the closed-form ratio needs that to be a whole number
// of cycles. With f_h - f_g = (l - k) / T that holds whenever every start time
// is a multiple of T / |l - k| (the presets use spacing = 2 T). Other spacings
// are legal captures; they need the model fit.
//
// Arrangement: whatever the layout's arrange() says (layout/arrangement.hpp;
// any registered layout that has one). The built-in ones:
//  - sequential:   one plane per subframe, one slot per subframe
//  - checkerboard: subframes 2i (even pixels) and 2i + 1 (odd pixels) share
//                  plane i and slot i; an odd count leaves the odd pixels of
//                  the last plane unmeasured
//  - dual_sensor:  one plane per subframe; subframes 2i and 2i + 1 expose at
//                  once in slot i, on sensor 0 and sensor 1
// With `simultaneous`, every slot starts at first_start_s: an idealised rig
// with one sensor per subframe (the format allows it; no single sensor can).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "../core/capture.hpp"
#include "../core/constants.hpp"
#include "../core/error.hpp"
#include "../core/plan.hpp"
#include "../layout/arrangement.hpp"
#include "../layout/registry.hpp"

namespace dtof::sim {

enum class plan_kind { three, quadrature };

inline std::string_view plan_name(plan_kind p) {
    return p == plan_kind::three ? "three" : "quadrature";
}

inline plan_kind plan_kind_of(std::string_view name) {
    if (name == "three") return plan_kind::three;
    if (name == "quadrature") return plan_kind::quadrature;
    throw domain_error("unknown subframe plan \"" + std::string(name) +
                       "\"; expected three or quadrature");
}

/// One subframe of a plan before it is placed in time.
struct planned_subframe {
    bool heterodyne = false;
    double phase_rad = 0.0;
};

inline std::vector<planned_subframe> plan_subframes(plan_kind p) {
    if (p == plan_kind::three) return {{true, 0.0}, {false, 0.0}, {false, pi / 2}};
    return {{true, 0.0}, {false, 0.0}, {true, pi / 2}, {false, pi / 2}};
}

struct capture_timing {
    double spacing_s = 3e-3;    ///< between consecutive exposure slots
    double first_start_s = 0.0; ///< start of slot 0
    bool simultaneous = false;  ///< every slot at first_start_s
    /// Depth is reported at this instant; unset: the start of slot 0.
    std::optional<double> reference_time_s;
};

/// A small sensor-1 to sensor-0 registration: a shift of a fraction of a
/// pixel with a slight rotation and scale, as two aligned sensors show.
inline affine2 default_registration() {
    return affine2{{1.001, -0.002, 0.40, 0.002, 1.001, -0.30}};
}

struct meta_request {
    frequency_plan plan;
    plan_kind subframes = plan_kind::three;
    std::string layout = "sequential";
    int width = 160;
    int height = 120;
    capture_timing timing{};
    std::vector<harmonic> illumination_harmonics{{1.0, 0.0}};
    std::vector<harmonic> sensor_harmonics{{1.0, 0.0}};
    std::optional<pinhole> camera;
    /// Layouts with a second sensor; unset: default_registration().
    std::optional<affine2> registration;
};

/// The capture_meta of a plan arranged by the layout named r.layout in the
/// global registry (built-in or registered by the program): the layout's
/// arrange() places the subframes, its slots set the start times, and
/// check_arrangement() proves the result before it is returned.
inline capture_meta make_meta(const meta_request& r) {
    const auto planned = plan_subframes(r.subframes);
    const any_layout layout = layout_registry::global().make(r.layout);
    const int n = static_cast<int>(planned.size());
    const arrangement a = layout.arrange(n);
    capture_meta m;
    m.width = r.width;
    m.height = r.height;
    m.exposure_s = r.plan.exposure_s();
    m.illumination_hz = r.plan.illumination_hz();
    m.illumination_harmonics = r.illumination_harmonics;
    m.sensor_harmonics = r.sensor_harmonics;
    m.layout = r.layout;
    m.camera = r.camera;
    m.subframes.resize(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
        auto& s = m.subframes[static_cast<std::size_t>(j)];
        const auto& p = planned[static_cast<std::size_t>(j)];
        s.sensor_frequency_hz = p.heterodyne ? r.plan.heterodyne_hz() : r.plan.illumination_hz();
        s.phase_rad = p.phase_rad;
        const int slot = a.subframes[static_cast<std::size_t>(j)].slot;
        s.start_s = r.timing.simultaneous ? r.timing.first_start_s
                                          : r.timing.first_start_s + slot * r.timing.spacing_s;
    }
    apply_placements(a, m);
    // a second sensor needs the map from its pixels to sensor 0's
    if (a.sensors() > 1) m.registration = r.registration.value_or(default_registration());
    m.reference_time_s = r.timing.reference_time_s.value_or(r.timing.first_start_s);
    check_arrangement(layout, m);
    return m;
}

} // namespace dtof::sim
