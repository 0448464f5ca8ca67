#pragma once
// The library's pixel kernels, each described once (kernel.hpp says what a
// descriptor holds), and library_kernels, the list the dispatch library, the
// benchmarks and the tests are built from. Adding a kernel: its op (ops.hpp),
// its reference (reference_pixels.hpp) and a descriptor added to the list.
//
//   ratio_velocity_kernel       heterodyne h, homodyne m -> v            (exact inversion)
//   phase_depth_kernel          m0, m90 -> phase, depth, magnitude       (atan2(-m90, m0), hypot)
//   quadrature_velocity_kernel  h0, h90, m0, m90 -> v, phase, depth, |M|
//   corrected_depth3_kernel     h0, m0, m90 -> v, and phase, depth, amplitude at t_ref
//   corrected_depth4_kernel     h0, h90, m0, m90 -> the same with the quadrature ratio
#include <array>
#include <string_view>

#include "detail/ops.hpp"
#include "kernel.hpp"
#include "maps.hpp"
#include "reference_pixels.hpp"

namespace dtof::kernels {

namespace detail {
using pr = reference::pixel_result;
} // namespace detail

struct ratio_velocity_kernel {
    static constexpr std::string_view name = "ratio";
    static constexpr const char* function = "ratio_velocity";
    template <class S>
    using planes = ratio_planes<S>;
    using maps = velocity_maps;
    static constexpr std::array<const char*, 2> input_names{"heterodyne", "homodyne"};
    static constexpr std::array<const char*, 1> output_names{"velocity"};
    template <class S>
    static constexpr std::array<image_view<const S>, 2> inputs(const planes<S>& p) {
        return {p.heterodyne, p.homodyne};
    }
    static constexpr std::array<image_view<float>, 1> outputs(const maps& m) {
        return {m.velocity};
    }
    template <class C>
    DTOF_KERNEL_INLINE static constexpr detail::ratio_op<C> make_op(const C& c,
                                                                    const row_job& job) {
        return {c, job.min_magnitude, job.max_speed};
    }
    template <class S>
    static detail::pr reference(const frequency_plan& plan,
                                             const std::array<S, 2>& s, bool masked,
                                             const pixel_options& opt, no_arguments) {
        return ::dtof::kernels::reference::ratio_pixel(plan, s[0], s[1], masked, opt);
    }
    static constexpr std::array<double detail::pr::*, 1> reference_outputs{&detail::pr::velocity};
};

struct phase_depth_kernel {
    static constexpr std::string_view name = "phase";
    static constexpr const char* function = "phase_depth";
    template <class S>
    using planes = homodyne_planes<S>;
    using maps = phase_maps;
    static constexpr std::array<const char*, 2> input_names{"m0", "m90"};
    static constexpr std::array<const char*, 3> output_names{"phase", "depth", "magnitude"};
    template <class S>
    static constexpr std::array<image_view<const S>, 2> inputs(const planes<S>& p) {
        return {p.m0, p.m90};
    }
    static constexpr std::array<image_view<float>, 3> outputs(const maps& m) {
        return {m.phase, m.depth, m.magnitude};
    }
    template <class C>
    DTOF_KERNEL_INLINE static constexpr detail::phase_op<C> make_op(const C& c,
                                                                    const row_job& job) {
        return {c, job.min_magnitude, job.gain};
    }
    template <class S>
    static detail::pr reference(const frequency_plan& plan,
                                             const std::array<S, 2>& s, bool masked,
                                             const pixel_options& opt, no_arguments) {
        return ::dtof::kernels::reference::phase_pixel(plan, s[0], s[1], masked, opt);
    }
    static constexpr std::array<double detail::pr::*, 3> reference_outputs{
        &detail::pr::phase, &detail::pr::depth, &detail::pr::magnitude};
};

struct quadrature_velocity_kernel {
    static constexpr std::string_view name = "quadrature";
    static constexpr const char* function = "quadrature_velocity";
    template <class S>
    using planes = quadrature_planes<S>;
    using maps = quadrature_maps;
    static constexpr std::array<const char*, 4> input_names{"h0", "h90", "m0", "m90"};
    static constexpr std::array<const char*, 4> output_names{"velocity", "phase", "depth",
                                                             "magnitude"};
    template <class S>
    static constexpr std::array<image_view<const S>, 4> inputs(const planes<S>& p) {
        return {p.h0, p.h90, p.m0, p.m90};
    }
    static constexpr std::array<image_view<float>, 4> outputs(const maps& m) {
        return {m.velocity, m.phase, m.depth, m.magnitude};
    }
    template <class C>
    DTOF_KERNEL_INLINE static constexpr detail::quadrature_op<C> make_op(const C& c,
                                                                         const row_job& job) {
        return {c, job.min_magnitude, job.max_speed, job.gain};
    }
    template <class S>
    static detail::pr reference(const frequency_plan& plan,
                                             const std::array<S, 4>& s, bool masked,
                                             const pixel_options& opt, no_arguments) {
        return ::dtof::kernels::reference::quadrature_pixel(plan, s[0], s[1], s[2], s[3], masked, opt);
    }
    static constexpr std::array<double detail::pr::*, 4> reference_outputs{
        &detail::pr::velocity, &detail::pr::phase, &detail::pr::depth, &detail::pr::magnitude};
};

/// The velocity-corrected depth of 3 subframes (h0, m0, m90; r = h0 / m0).
struct corrected_depth3_kernel {
    static constexpr std::string_view name = "corrected3";
    static constexpr const char* function = "corrected_depth";
    template <class S>
    using planes = ratio_depth_planes<S>;
    using maps = corrected_maps;
    using arguments = time_shift;
    static constexpr std::array<const char*, 3> input_names{"h0", "m0", "m90"};
    static constexpr std::array<const char*, 4> output_names{"velocity", "phase", "depth",
                                                             "amplitude"};
    template <class S>
    static constexpr std::array<image_view<const S>, 3> inputs(const planes<S>& p) {
        return {p.h0, p.m0, p.m90};
    }
    static constexpr std::array<image_view<float>, 4> outputs(const maps& m) {
        return {m.velocity, m.phase, m.depth, m.amplitude};
    }
    template <class C>
    DTOF_KERNEL_INLINE static constexpr detail::corrected_op<C, false> make_op(const C& c,
                                                                               const row_job& job) {
        return {c, job.min_magnitude, job.max_speed, job.mid_minus_ref, job.gain};
    }
    template <class S>
    static detail::pr reference(const frequency_plan& plan,
                                             const std::array<S, 3>& s, bool masked,
                                             const pixel_options& opt, const time_shift& t) {
        return ::dtof::kernels::reference::corrected_pixel(plan, false, s[0], S(0), s[1], s[2], t.mid_minus_ref_s,
                                          masked, opt);
    }
    static constexpr std::array<double detail::pr::*, 4> reference_outputs{
        &detail::pr::velocity, &detail::pr::phase, &detail::pr::depth, &detail::pr::amplitude};
};

/// The velocity-corrected depth of 4 subframes (h0, h90, m0, m90; the quadrature ratio).
struct corrected_depth4_kernel {
    static constexpr std::string_view name = "corrected4";
    static constexpr const char* function = "corrected_depth";
    template <class S>
    using planes = quadrature_planes<S>;
    using maps = corrected_maps;
    using arguments = time_shift;
    static constexpr std::array<const char*, 4> input_names{"h0", "h90", "m0", "m90"};
    static constexpr std::array<const char*, 4> output_names{"velocity", "phase", "depth",
                                                             "amplitude"};
    template <class S>
    static constexpr std::array<image_view<const S>, 4> inputs(const planes<S>& p) {
        return {p.h0, p.h90, p.m0, p.m90};
    }
    static constexpr std::array<image_view<float>, 4> outputs(const maps& m) {
        return {m.velocity, m.phase, m.depth, m.amplitude};
    }
    template <class C>
    DTOF_KERNEL_INLINE static constexpr detail::corrected_op<C, true> make_op(const C& c,
                                                                              const row_job& job) {
        return {c, job.min_magnitude, job.max_speed, job.mid_minus_ref, job.gain};
    }
    template <class S>
    static detail::pr reference(const frequency_plan& plan,
                                             const std::array<S, 4>& s, bool masked,
                                             const pixel_options& opt, const time_shift& t) {
        return ::dtof::kernels::reference::corrected_pixel(plan, true, s[0], s[1], s[2], s[3], t.mid_minus_ref_s,
                                          masked, opt);
    }
    static constexpr std::array<double detail::pr::*, 4> reference_outputs{
        &detail::pr::velocity, &detail::pr::phase, &detail::pr::depth, &detail::pr::amplitude};
};

/// Every kernel of the library: the dispatch library's tables, the benchmarks
/// and the tests are generated from this list.
using library_kernels = kernel_list<ratio_velocity_kernel, phase_depth_kernel,
                                    quadrature_velocity_kernel, corrected_depth3_kernel,
                                    corrected_depth4_kernel>;

} // namespace dtof::kernels
