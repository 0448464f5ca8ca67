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
// Three forms of each:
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
#include "detail/entry.hpp"
#include "detail/ops.hpp"
#include "detail/prepare.hpp"
#include "maps.hpp"
#include "plan_constants.hpp"
#include "reason.hpp"
#include "row_pool.hpp"

namespace dtof::kernels {

namespace detail {

template <class Sample>
constexpr void check_sample() {
    static_assert(
        std::is_same_v<Sample, float> || std::is_same_v<Sample, std::uint16_t>,
        "dtof::kernels: input planes are float (electrons) or std::uint16_t (digital numbers)");
}

/// Runs kernel K over a checked job, on this thread or the pool.
template <kernel_id K, class A, class C, class Sample>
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

/// A plan folded in: the run-time constants are unused.
template <kernel_id K, frequency_plan Plan, class A, class Sample>
void execute_fixed(const row_job& job, const pixel_options& opt) {
    execute<K, A, fixed_constants<Plan>, Sample>(job, runtime_constants{}, opt);
}
/// A plan known at run time.
template <kernel_id K, class A, class Sample>
void execute_runtime(const char* name, const plan_constants& plan, const row_job& job,
                     const pixel_options& opt) {
    check_plan(name, plan);
    execute<K, A, runtime_constants, Sample>(job, make_runtime_constants(plan), opt);
}

} // namespace detail

// ---- (a) exact ratio -> velocity ------------------------------------------------------------

template <frequency_plan Plan, class Arch, class Sample>
void ratio_velocity(Arch, const ratio_planes<Sample>& in, const velocity_maps& out,
                    const pixel_options& opt = {}) {
    detail::execute_fixed<detail::kernel_id::ratio, Plan, Arch, Sample>(
        detail::ratio_job(in, out, opt, Arch::alignment()), opt);
}
template <frequency_plan Plan, class Sample>
void ratio_velocity(const ratio_planes<Sample>& in, const velocity_maps& out,
                    const pixel_options& opt = {}) {
    ratio_velocity<Plan>(xsimd::default_arch{}, in, out, opt);
}
template <class Arch, class Sample>
void ratio_velocity(Arch, const plan_constants& plan, const ratio_planes<Sample>& in,
                    const velocity_maps& out, const pixel_options& opt = {}) {
    detail::execute_runtime<detail::kernel_id::ratio, Arch, Sample>(
        "ratio_velocity", plan, detail::ratio_job(in, out, opt, Arch::alignment()), opt);
}

// ---- (b) homodyne quadrature -> phase, depth, magnitude ----------------------------------------

template <frequency_plan Plan, class Arch, class Sample>
void phase_depth(Arch, const homodyne_planes<Sample>& in, const phase_maps& out,
                 const pixel_options& opt = {}) {
    detail::execute_fixed<detail::kernel_id::phase, Plan, Arch, Sample>(
        detail::phase_job(in, out, opt, Arch::alignment()), opt);
}
template <frequency_plan Plan, class Sample>
void phase_depth(const homodyne_planes<Sample>& in, const phase_maps& out,
                 const pixel_options& opt = {}) {
    phase_depth<Plan>(xsimd::default_arch{}, in, out, opt);
}
template <class Arch, class Sample>
void phase_depth(Arch, const plan_constants& plan, const homodyne_planes<Sample>& in,
                 const phase_maps& out, const pixel_options& opt = {}) {
    detail::execute_runtime<detail::kernel_id::phase, Arch, Sample>(
        "phase_depth", plan, detail::phase_job(in, out, opt, Arch::alignment()), opt);
}

// ---- (c) quadrature velocity
// ---------------------------------------------------------------------

template <frequency_plan Plan, class Arch, class Sample>
void quadrature_velocity(Arch, const quadrature_planes<Sample>& in, const quadrature_maps& out,
                         const pixel_options& opt = {}) {
    detail::execute_fixed<detail::kernel_id::quadrature, Plan, Arch, Sample>(
        detail::quadrature_job(in, out, opt, Arch::alignment()), opt);
}
template <frequency_plan Plan, class Sample>
void quadrature_velocity(const quadrature_planes<Sample>& in, const quadrature_maps& out,
                         const pixel_options& opt = {}) {
    quadrature_velocity<Plan>(xsimd::default_arch{}, in, out, opt);
}
template <class Arch, class Sample>
void quadrature_velocity(Arch, const plan_constants& plan, const quadrature_planes<Sample>& in,
                         const quadrature_maps& out, const pixel_options& opt = {}) {
    detail::execute_runtime<detail::kernel_id::quadrature, Arch, Sample>(
        "quadrature_velocity", plan, detail::quadrature_job(in, out, opt, Arch::alignment()), opt);
}

// ---- (d) velocity-corrected depth (3 or 4 subframes)
// ---------------------------------------------- mid_minus_ref_s: t_mid - t_ref [s], t_mid the
// midpoint the homodyne phase refers to.

template <frequency_plan Plan, class Arch, class Sample>
void corrected_depth(Arch, const ratio_depth_planes<Sample>& in, const corrected_maps& out,
                     double mid_minus_ref_s, const pixel_options& opt = {}) {
    detail::execute_fixed<detail::kernel_id::corrected3, Plan, Arch, Sample>(
        detail::corrected_job(in, out, mid_minus_ref_s, opt, Arch::alignment()), opt);
}
template <frequency_plan Plan, class Arch, class Sample>
void corrected_depth(Arch, const quadrature_planes<Sample>& in, const corrected_maps& out,
                     double mid_minus_ref_s, const pixel_options& opt = {}) {
    detail::execute_fixed<detail::kernel_id::corrected4, Plan, Arch, Sample>(
        detail::corrected_job(in, out, mid_minus_ref_s, opt, Arch::alignment()), opt);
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
void corrected_depth(Arch, const plan_constants& plan, const ratio_depth_planes<Sample>& in,
                     const corrected_maps& out, double mid_minus_ref_s,
                     const pixel_options& opt = {}) {
    detail::execute_runtime<detail::kernel_id::corrected3, Arch, Sample>(
        "corrected_depth", plan,
        detail::corrected_job(in, out, mid_minus_ref_s, opt, Arch::alignment()), opt);
}
template <class Arch, class Sample>
void corrected_depth(Arch, const plan_constants& plan, const quadrature_planes<Sample>& in,
                     const corrected_maps& out, double mid_minus_ref_s,
                     const pixel_options& opt = {}) {
    detail::execute_runtime<detail::kernel_id::corrected4, Arch, Sample>(
        "corrected_depth", plan,
        detail::corrected_job(in, out, mid_minus_ref_s, opt, Arch::alignment()), opt);
}

} // namespace dtof::kernels
