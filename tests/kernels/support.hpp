#pragma once
// Test support for the pixel kernels: padded planes, the ways a kernel can be
// run (dispatched per instruction set, folded-plan tables per instruction set,
// header-only), and the comparison against the double-precision reference.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <dtof/core/plan.hpp>
#include <dtof/kernels/dispatch.hpp>
#include <dtof/kernels/library_kernels.hpp>
#include <dtof/kernels/pixel_kernels.hpp>
#include <dtof/kernels/reference.hpp>

#include "test_plan.hpp"

namespace kt {

using namespace dtof;
using namespace dtof::kernels;
namespace kd = dtof::kernels::detail;

/// Folded-plan tables (test_plan) compiled per instruction set in this folder.
const dispatcher<library_kernels>& fixed_tables();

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

/// The kernels of library_kernels, by their place in the list (names for the
/// tests that expect something of one kernel).
enum class kernel { ratio, phase, quadrature, corrected3, corrected4 };

/// Calls f.template operator()<K>() with the descriptor of kernel k.
template <class F>
void visit(kernel k, F&& f) {
    std::size_t i = 0;
    for_each_kernel(library_kernels{}, [&]<class K>() {
        if (i++ == static_cast<std::size_t>(k)) f.template operator()<K>();
    });
}
template <kernel k, class... K>
constexpr std::string_view name_at(kernel_list<K...>) {
    constexpr std::string_view names[] = {K::name...};
    return names[static_cast<std::size_t>(k)];
}
static_assert(name_at<kernel::ratio>(library_kernels{}) == "ratio" &&
                  name_at<kernel::phase>(library_kernels{}) == "phase" &&
                  name_at<kernel::quadrature>(library_kernels{}) == "quadrature" &&
                  name_at<kernel::corrected3>(library_kernels{}) == "corrected3" &&
                  name_at<kernel::corrected4>(library_kernels{}) == "corrected4",
              "the named kernels of the tests are library_kernels in its order");

/// Every kernel of library_kernels.
inline const std::vector<kernel> all_kernels = [] {
    std::vector<kernel> r;
    for (std::size_t i = 0; i < library_kernels::size; ++i)
        r.push_back(static_cast<kernel>(i));
    return r;
}();

inline std::string kernel_name(kernel k) {
    std::string n;
    visit(k, [&]<class K>() { n = std::string(K::name); });
    return n;
}
inline int input_count(kernel k) {
    int n = 0;
    visit(k, [&]<class K>() { n = kernel_inputs<K>; });
    return n;
}
inline int output_count(kernel k) {
    int n = 0;
    visit(k, [&]<class K>() { n = kernel_outputs<K>; });
    return n;
}
/// Which of (h0, h90, m0, m90) input i of kernel k is, from its name.
inline int input_role(kernel k, int i) {
    std::string n;
    visit(k, [&]<class K>() { n = K::input_names[std::size_t(i)]; });
    if (n == "h0" || n == "heterodyne") return 0;
    if (n == "h90") return 1;
    if (n == "m0" || n == "homodyne") return 2;
    return 3;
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
    for (isa i : fixed_tables().available())
        r.push_back({runner::fixed, i});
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
    const bool masked = opt.saturation_mask.data && opt.saturation_mask(x, y) != 0;
    reference::pixel_result r;
    visit(k, [&]<class K>() {
        std::array<S, kernel_inputs<K>> s;
        for (std::size_t i = 0; i < s.size(); ++i)
            s[i] = in.p[i].at(x, y);
        kernel_arguments<K> args{};
        if constexpr (std::is_same_v<kernel_arguments<K>, time_shift>) args.mid_minus_ref_s = dt;
        r = K::reference(plan, s, masked, opt, args);
    });
    return r;
}

/// The kernel's value of output `i` against the reference, in the order of the maps struct.
inline double expected_output(kernel k, const reference::pixel_result& p, int i) {
    double v = 0;
    visit(k, [&]<class K>() { v = p.*K::reference_outputs[std::size_t(i)]; });
    return v;
}
enum class quantity { velocity, phase, depth, magnitude };
inline quantity quantity_of(kernel k, int i) {
    std::string n;
    visit(k, [&]<class K>() { n = K::output_names[std::size_t(i)]; });
    if (n == "velocity") return quantity::velocity;
    if (n == "phase") return quantity::phase;
    if (n == "depth") return quantity::depth;
    return quantity::magnitude;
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
