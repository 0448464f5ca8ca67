#pragma once
// Test support for the pixel kernels: padded planes, the ways a kernel can be
// run (dispatched per instruction set, folded-plan tables per instruction set,
// header-only), and the comparison against the double-precision reference.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <dtof/core/plan.hpp>
#include <dtof/kernels/detail/entry.hpp>
#include <dtof/kernels/detail/prepare.hpp>
#include <dtof/kernels/detail/run_table.hpp>
#include <dtof/kernels/dispatch.hpp>
#include <dtof/kernels/pixel_kernels.hpp>
#include <dtof/kernels/reference.hpp>

namespace kt {

using namespace dtof;
using namespace dtof::kernels;
namespace kd = dtof::kernels::detail;

inline constexpr frequency_plan test_plan = design<mhz(30), ms(1.5)>();

/// Folded-plan tables (test_plan) compiled per instruction set in this folder.
const kd::isa_table* fixed_table(isa which);

/// A plane with `pad` extra elements per row (filled with a sentinel) so
/// strides differ from widths and writes past a row are caught.
template <class T>
struct plane {
    int width = 0, height = 0, pad = 0;
    std::vector<T> data;
    plane() = default;
    plane(int w, int h, int p, T fill)
        : width(w), height(h), pad(p), data(std::size_t(w + p) * h + 1, fill) {}
    std::ptrdiff_t stride() const { return width + pad; }
    T& at(int x, int y) { return data[std::size_t(y) * stride() + x]; }
    const T& at(int x, int y) const { return data[std::size_t(y) * stride() + x]; }
    image_view<T> view() { return {data.data(), width, height, stride()}; }
    image_view<const T> cview() const { return {data.data(), width, height, stride()}; }
};

enum class kernel { ratio, phase, quadrature, corrected3, corrected4 };
inline constexpr kernel all_kernels[] = {kernel::ratio, kernel::phase, kernel::quadrature,
                                         kernel::corrected3, kernel::corrected4};

inline const char* kernel_name(kernel k) {
    switch (k) {
    case kernel::ratio:
        return "ratio_velocity";
    case kernel::phase:
        return "phase_depth";
    case kernel::quadrature:
        return "quadrature_velocity";
    case kernel::corrected3:
        return "corrected_depth/3";
    case kernel::corrected4:
        return "corrected_depth/4";
    }
    return "?";
}
inline int input_count(kernel k) {
    switch (k) {
    case kernel::ratio:
    case kernel::phase:
        return 2;
    case kernel::corrected3:
        return 3;
    default:
        return 4;
    }
}
inline int output_count(kernel k) {
    switch (k) {
    case kernel::ratio:
        return 1;
    case kernel::phase:
        return 3;
    default:
        return 4;
    }
}

/// Inputs of one kernel call in the order of its planes struct
/// (ratio: h, m; phase: m0, m90; quadrature and corrected4: h0, h90, m0, m90; corrected3: h0, m0,
/// m90).
template <class S>
struct inputs {
    std::vector<plane<S>> p;
};

/// Outputs in the order of its maps struct, plus the reason mask.
struct outputs {
    std::vector<plane<float>> o;
    plane<std::uint8_t> reason;
    outputs(kernel k, int w, int h, int pad) : reason(w, h, pad, 0xEE) {
        for (int i = 0; i < output_count(k); ++i)
            o.emplace_back(w, h, pad, -12345.0f);
    }
    image_view<float> v(int i) { return o[std::size_t(i)].view(); }
};

/// How a kernel is run.
struct runner {
    enum kind { dispatched, fixed, header_template, header_runtime } how;
    isa set = isa::sse2;
    std::string name() const {
        switch (how) {
        case dispatched:
            return "dispatched/" + std::string(isa_name(set));
        case fixed:
            return "folded-plan/" + std::string(isa_name(set));
        case header_template:
            return "header-only folded-plan/default_arch";
        case header_runtime:
            return "header-only run-time plan/default_arch";
        }
        return "?";
    }
};

/// Every way this build and CPU can run the kernels.
inline std::vector<runner> all_runners() {
    std::vector<runner> r;
    for (isa i : available_isas())
        r.push_back({runner::dispatched, i});
    for (isa i : {isa::sse2, isa::sse4_2, isa::avx2, isa::avx512bw})
        if (fixed_table(i) && cpu_supports(i)) r.push_back({runner::fixed, i});
    r.push_back({runner::header_template, isa::sse2});
    r.push_back({runner::header_runtime, isa::sse2});
    return r;
}

/// Runs kernel k the way `how` says (defined once, in run.cpp: the header-only
/// kernels it instantiates are the costliest code of the suite to compile).
template <class S>
void run(const runner& how, kernel k, const plan_constants& pc, const inputs<S>& in, outputs& out,
         const pixel_options& opt, double dt);
extern template void run<float>(const runner&, kernel, const plan_constants&, const inputs<float>&,
                                outputs&, const pixel_options&, double);
extern template void run<std::uint16_t>(const runner&, kernel, const plan_constants&,
                                        const inputs<std::uint16_t>&, outputs&,
                                        const pixel_options&, double);

/// The reference result of pixel (x, y).
template <class S>
reference::pixel_result expected(const frequency_plan& plan, kernel k, const inputs<S>& in, int x,
                                 int y, const pixel_options& opt, double dt) {
    auto s = [&](int i) { return in.p[std::size_t(i)].at(x, y); };
    const bool masked = opt.saturation_mask.data && opt.saturation_mask(x, y) != 0;
    switch (k) {
    case kernel::ratio:
        return reference::ratio_pixel(plan, s(0), s(1), masked, opt);
    case kernel::phase:
        return reference::phase_pixel(plan, s(0), s(1), masked, opt);
    case kernel::quadrature:
        return reference::quadrature_pixel(plan, s(0), s(1), s(2), s(3), masked, opt);
    case kernel::corrected3:
        return reference::corrected_pixel(plan, false, s(0), S(0), s(1), s(2), dt, masked, opt);
    case kernel::corrected4:
        return reference::corrected_pixel(plan, true, s(0), s(1), s(2), s(3), dt, masked, opt);
    }
    return {};
}

/// The kernel's value of output `i` against the reference, in the order of the maps struct.
inline double expected_output(kernel k, const reference::pixel_result& p, int i) {
    switch (k) {
    case kernel::ratio:
        return p.velocity;
    case kernel::phase:
        return i == 0 ? p.phase : i == 1 ? p.depth : p.magnitude;
    case kernel::quadrature:
        return i == 0 ? p.velocity : i == 1 ? p.phase : i == 2 ? p.depth : p.magnitude;
    default:
        return i == 0 ? p.velocity : i == 1 ? p.phase : i == 2 ? p.depth : p.amplitude;
    }
}
enum class quantity { velocity, phase, depth, magnitude };
inline quantity quantity_of(kernel k, int i) {
    switch (k) {
    case kernel::ratio:
        return quantity::velocity;
    case kernel::phase:
        return i == 0 ? quantity::phase : i == 1 ? quantity::depth : quantity::magnitude;
    default:
        return i == 0   ? quantity::velocity
               : i == 1 ? quantity::phase
               : i == 2 ? quantity::depth
                        : quantity::magnitude;
    }
}

/// Tolerances of the kernels against the reference (float32 against double).
inline constexpr double phase_tol = 2e-6;     // rad
inline constexpr double velocity_rel = 1e-5;  // relative
inline constexpr double velocity_abs = 1e-4;  // m/s
inline constexpr double magnitude_rel = 1e-6; // relative
inline double
depth_tol(const frequency_plan& plan) { // phase_tol in metres, plus float rounding of depth
    return phase_tol * speed_of_light / (2.0 * plan.illumination_rad_s()) + 1e-6;
}

/// Wrapped difference of two phases in [0, 2 pi).
inline double phase_difference(double a, double b) {
    double d = std::fmod(std::fabs(a - b), two_pi);
    return d > pi ? two_pi - d : d;
}

/// Whether the reference pixel sits so close to a validity threshold that float
/// and double may honestly disagree.
inline bool marginal(const reference::pixel_result& raw_ref, kernel k, const pixel_options& opt) {
    (void)k;
    const double v = std::fabs(raw_ref.velocity);
    const double vmax = opt.max_speed_mps;
    if (std::isfinite(vmax) && std::fabs(v - vmax) < 1e-4 * vmax) return true;
    const double mmin = opt.min_magnitude_e;
    if (mmin > 0 && std::fabs(raw_ref.tested_magnitude - mmin) < 1e-4 * mmin) return true;
    return false;
}

struct comparison {
    long compared = 0, valid = 0, reasons_checked = 0;
    double worst_phase = 0, worst_velocity_excess = 0, worst_magnitude_rel = 0, worst_depth = 0;
};

} // namespace kt
