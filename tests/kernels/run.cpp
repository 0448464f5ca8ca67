// The one translation unit that instantiates the header-only kernels of the
// tests (folded plan and run-time plan, xsimd::default_arch).
#include "support.hpp"

namespace kt {

template <class S>
void run(const runner& how, kernel k, const plan_constants& pc, const inputs<S>& in, outputs& out,
         const pixel_options& opt, double dt) {
    auto c = [&](int i) { return in.p[std::size_t(i)].cview(); };
    const ratio_planes<S> rp{c(0), c(1)};
    const homodyne_planes<S> hp{c(0), c(1)};
    const quadrature_planes<S> qp =
        input_count(k) == 4 ? quadrature_planes<S>{c(0), c(1), c(2), c(3)} : quadrature_planes<S>{};
    const ratio_depth_planes<S> dp =
        input_count(k) == 3 ? ratio_depth_planes<S>{c(0), c(1), c(2)} : ratio_depth_planes<S>{};
    const auto rv = out.reason.view();
    const velocity_maps vm = k == kernel::ratio ? velocity_maps{out.v(0), rv} : velocity_maps{};
    const phase_maps pm =
        k == kernel::phase ? phase_maps{out.v(0), out.v(1), out.v(2), rv} : phase_maps{};
    const quadrature_maps qm = k == kernel::quadrature
                                   ? quadrature_maps{out.v(0), out.v(1), out.v(2), out.v(3), rv}
                                   : quadrature_maps{};
    const corrected_maps cm = (k == kernel::corrected3 || k == kernel::corrected4)
                                  ? corrected_maps{out.v(0), out.v(1), out.v(2), out.v(3), rv}
                                  : corrected_maps{};
    const bool u16 = std::is_same_v<S, std::uint16_t>;
    switch (how.how) {
    case runner::dispatched:
        switch (k) {
        case kernel::ratio:
            return dispatched::ratio_velocity(pc, rp, vm, opt, how.set);
        case kernel::phase:
            return dispatched::phase_depth(pc, hp, pm, opt, how.set);
        case kernel::quadrature:
            return dispatched::quadrature_velocity(pc, qp, qm, opt, how.set);
        case kernel::corrected3:
            return dispatched::corrected_depth(pc, dp, cm, dt, opt, how.set);
        case kernel::corrected4:
            return dispatched::corrected_depth(pc, qp, cm, dt, opt, how.set);
        }
        return;
    case runner::fixed: {
        const auto* t = fixed_table(how.set);
        const std::size_t align = t->alignment;
        switch (k) {
        case kernel::ratio:
            return kd::run_table(*t, kd::kernel_id::ratio, u16, pc,
                                 kd::ratio_job(rp, vm, opt, align), opt);
        case kernel::phase:
            return kd::run_table(*t, kd::kernel_id::phase, u16, pc,
                                 kd::phase_job(hp, pm, opt, align), opt);
        case kernel::quadrature:
            return kd::run_table(*t, kd::kernel_id::quadrature, u16, pc,
                                 kd::quadrature_job(qp, qm, opt, align), opt);
        case kernel::corrected3:
            return kd::run_table(*t, kd::kernel_id::corrected3, u16, pc,
                                 kd::corrected_job(dp, cm, dt, opt, align), opt);
        case kernel::corrected4:
            return kd::run_table(*t, kd::kernel_id::corrected4, u16, pc,
                                 kd::corrected_job(qp, cm, dt, opt, align), opt);
        }
        return;
    }
    case runner::header_template:
        switch (k) {
        case kernel::ratio:
            return ratio_velocity<test_plan>(rp, vm, opt);
        case kernel::phase:
            return phase_depth<test_plan>(hp, pm, opt);
        case kernel::quadrature:
            return quadrature_velocity<test_plan>(qp, qm, opt);
        case kernel::corrected3:
            return corrected_depth<test_plan>(dp, cm, dt, opt);
        case kernel::corrected4:
            return corrected_depth<test_plan>(qp, cm, dt, opt);
        }
        return;
    case runner::header_runtime:
        switch (k) {
        case kernel::ratio:
            return ratio_velocity(xsimd::default_arch{}, pc, rp, vm, opt);
        case kernel::phase:
            return phase_depth(xsimd::default_arch{}, pc, hp, pm, opt);
        case kernel::quadrature:
            return quadrature_velocity(xsimd::default_arch{}, pc, qp, qm, opt);
        case kernel::corrected3:
            return corrected_depth(xsimd::default_arch{}, pc, dp, cm, dt, opt);
        case kernel::corrected4:
            return corrected_depth(xsimd::default_arch{}, pc, qp, cm, dt, opt);
        }
        return;
    }
}

template void run<float>(const runner&, kernel, const plan_constants&, const inputs<float>&,
                         outputs&, const pixel_options&, double);
template void run<std::uint16_t>(const runner&, kernel, const plan_constants&,
                                 const inputs<std::uint16_t>&, outputs&, const pixel_options&,
                                 double);

} // namespace kt
