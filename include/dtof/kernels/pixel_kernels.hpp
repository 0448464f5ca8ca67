#pragma once
// Fused single-pass pixel kernels (header-only). Each reads every input plane
// once and writes every output map once, over caller-owned strided views.
//
//   ratio_velocity    heterodyne h, homodyne m -> v            (exact inversion)
//   phase_depth       m0, m90 -> phase, depth, magnitude       (atan2(-m90, m0), hypot)
//   quadrature_velocity  h0, h90, m0, m90 -> v, phase, depth, |M|
//   corrected_depth   h0, m0, m90 (or h0, h90, m0, m90) -> v, and phase, depth,
//                     amplitude at t_ref (phase moved by dw (t_mid - t_ref),
//                     amplitude = |M| / (T sinc(dw T / 2) / 2))
//
// Any kernel descriptor K (kernels.hpp, or one of your own: kernel.hpp) runs as
//   run<K, plan>(Arch{}, in, out, opt[, args])   plan a template argument
//   run<K>(Arch{}, plan_constants, in, out, opt[, args])   plan known at run time
// and the library's kernels have named functions, three forms of each:
//   kernel<plan>(in, out, opt)              plan a template argument, xsimd::default_arch
//   kernel<plan>(Arch{}, in, out, opt)      any xsimd architecture tag
//   kernel(Arch{}, plan_constants, in, out, opt)   plan known at run time
// The compiled library (dtof/kernels/dispatch.hpp) picks the instruction set
// from the CPU at run time.
//
// Invalid pixels get NaN in every output and a reason bit (reason.hpp).
// Everything is checked before any pixel is touched (dtof::domain_error).
#include <cstdint>
#include <type_traits>

#include <xsimd/xsimd.hpp>

#include "../core/plan.hpp"
#include "detail/ops.hpp"
#include "detail/prepare.hpp"
#include "kernel.hpp"
#include "library_kernels.hpp"
#include "maps.hpp"
#include "plan_constants.hpp"
#include "reason.hpp"
#include "row_pool.hpp"

namespace dtof::kernels {

namespace detail {

/// Runs kernel K over a checked job, on this thread or the pool.
template <class K, class A, class C, class Sample>
void execute(const row_job& job, const runtime_constants& rc, const pixel_options& opt) {
    check_sample<Sample>();
    if (job.width <= 0 || job.height <= 0) return;
    auto rows = [&](int y0, int y1) {
        if (opt.require_aligned)
            kernel_rows<K, A, C, Sample, true>(job, rc, y0, y1);
        else
            kernel_rows<K, A, C, Sample, false>(job, rc, y0, y1);
    };
    if (opt.pool)
        opt.pool->run(job.height, rows);
    else
        rows(0, job.height);
}

} // namespace detail

/// Kernel K with the plan folded in, on architecture Arch.
template <class K, frequency_plan Plan, class Arch, class Planes>
void run(Arch, const Planes& in, const typename K::maps& out, const pixel_options& opt = {},
         const kernel_arguments<K>& args = {}) {
    detail::execute<K, Arch, folded_plan<Plan>, sample_of_t<Planes>>(
        make_row_job<K>(in, out, opt, Arch::alignment(), args), runtime_plan{}, opt);
}
/// Kernel K with a plan known at run time, on architecture Arch.
template <class K, class Arch, class Planes>
void run(Arch, const plan_constants& plan, const Planes& in, const typename K::maps& out,
         const pixel_options& opt = {}, const kernel_arguments<K>& args = {}) {
    const row_job job = make_row_job<K>(in, out, opt, Arch::alignment(), args);
    check_plan<K>(plan);
    detail::execute<K, Arch, runtime_plan, sample_of_t<Planes>>(job, detail::make_runtime_constants(plan), opt);
}

// ---- (a) exact ratio -> velocity ------------------------------------------------------------

template <frequency_plan Plan, class Arch, class Sample>
void ratio_velocity(Arch a, const ratio_planes<Sample>& in, const velocity_maps& out,
                    const pixel_options& opt = {}) {
    kernels::run<ratio_velocity_kernel, Plan>(a, in, out, opt);
}
template <frequency_plan Plan, class Sample>
void ratio_velocity(const ratio_planes<Sample>& in, const velocity_maps& out,
                    const pixel_options& opt = {}) {
    ratio_velocity<Plan>(xsimd::default_arch{}, in, out, opt);
}
template <class Arch, class Sample>
void ratio_velocity(Arch a, const plan_constants& plan, const ratio_planes<Sample>& in,
                    const velocity_maps& out, const pixel_options& opt = {}) {
    kernels::run<ratio_velocity_kernel>(a, plan, in, out, opt);
}

// ---- (b) homodyne quadrature -> phase, depth, magnitude ----------------------------------------

template <frequency_plan Plan, class Arch, class Sample>
void phase_depth(Arch a, const homodyne_planes<Sample>& in, const phase_maps& out,
                 const pixel_options& opt = {}) {
    kernels::run<phase_depth_kernel, Plan>(a, in, out, opt);
}
template <frequency_plan Plan, class Sample>
void phase_depth(const homodyne_planes<Sample>& in, const phase_maps& out,
                 const pixel_options& opt = {}) {
    phase_depth<Plan>(xsimd::default_arch{}, in, out, opt);
}
template <class Arch, class Sample>
void phase_depth(Arch a, const plan_constants& plan, const homodyne_planes<Sample>& in,
                 const phase_maps& out, const pixel_options& opt = {}) {
    kernels::run<phase_depth_kernel>(a, plan, in, out, opt);
}

// ---- (c) quadrature velocity -------------------------------------------------------------------

template <frequency_plan Plan, class Arch, class Sample>
void quadrature_velocity(Arch a, const quadrature_planes<Sample>& in, const quadrature_maps& out,
                         const pixel_options& opt = {}) {
    kernels::run<quadrature_velocity_kernel, Plan>(a, in, out, opt);
}
template <frequency_plan Plan, class Sample>
void quadrature_velocity(const quadrature_planes<Sample>& in, const quadrature_maps& out,
                         const pixel_options& opt = {}) {
    quadrature_velocity<Plan>(xsimd::default_arch{}, in, out, opt);
}
template <class Arch, class Sample>
void quadrature_velocity(Arch a, const plan_constants& plan, const quadrature_planes<Sample>& in,
                         const quadrature_maps& out, const pixel_options& opt = {}) {
    kernels::run<quadrature_velocity_kernel>(a, plan, in, out, opt);
}

// ---- (d) velocity-corrected depth (3 or 4 subframes) ------------------------------------------
// mid_minus_ref_s: t_mid - t_ref [s], t_mid the midpoint the homodyne phase refers to.

template <frequency_plan Plan, class Arch, class Sample>
void corrected_depth(Arch a, const ratio_depth_planes<Sample>& in, const corrected_maps& out,
                     double mid_minus_ref_s, const pixel_options& opt = {}) {
    kernels::run<corrected_depth3_kernel, Plan>(a, in, out, opt, time_shift{mid_minus_ref_s});
}
template <frequency_plan Plan, class Arch, class Sample>
void corrected_depth(Arch a, const quadrature_planes<Sample>& in, const corrected_maps& out,
                     double mid_minus_ref_s, const pixel_options& opt = {}) {
    kernels::run<corrected_depth4_kernel, Plan>(a, in, out, opt, time_shift{mid_minus_ref_s});
}
template <frequency_plan Plan, class Sample>
void corrected_depth(const ratio_depth_planes<Sample>& in, const corrected_maps& out,
                     double mid_minus_ref_s, const pixel_options& opt = {}) {
    corrected_depth<Plan>(xsimd::default_arch{}, in, out, mid_minus_ref_s, opt);
}
template <frequency_plan Plan, class Sample>
void corrected_depth(const quadrature_planes<Sample>& in, const corrected_maps& out,
                     double mid_minus_ref_s, const pixel_options& opt = {}) {
    corrected_depth<Plan>(xsimd::default_arch{}, in, out, mid_minus_ref_s, opt);
}
template <class Arch, class Sample>
void corrected_depth(Arch a, const plan_constants& plan, const ratio_depth_planes<Sample>& in,
                     const corrected_maps& out, double mid_minus_ref_s,
                     const pixel_options& opt = {}) {
    kernels::run<corrected_depth3_kernel>(a, plan, in, out, opt, time_shift{mid_minus_ref_s});
}
template <class Arch, class Sample>
void corrected_depth(Arch a, const plan_constants& plan, const quadrature_planes<Sample>& in,
                     const corrected_maps& out, double mid_minus_ref_s,
                     const pixel_options& opt = {}) {
    kernels::run<corrected_depth4_kernel>(a, plan, in, out, opt, time_shift{mid_minus_ref_s});
}

} // namespace dtof::kernels
