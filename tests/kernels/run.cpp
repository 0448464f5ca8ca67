// The one translation unit that instantiates the header-only kernels of the
// tests (folded plan and run-time plan, xsimd::default_arch).
#include <tuple>

#include "support.hpp"

namespace kt {

template <class S>
void run(const runner& how, kernel k, const plan_constants& pc, const inputs<S>& in, outputs& out,
         const pixel_options& opt, double dt) {
    visit(k, [&]<class K>() {
        // The planes and maps structs hold their views in the descriptor's order
        // (the maps' reason mask last).
        std::array<image_view<const S>, kernel_inputs<K>> iv;
        for (std::size_t i = 0; i < iv.size(); ++i)
            iv[i] = in.p[i].cview();
        std::array<image_view<float>, kernel_outputs<K>> ov;
        for (std::size_t o = 0; o < ov.size(); ++o)
            ov[o] = out.v(int(o));
        const auto planes = std::apply(
            [](auto... v) { return typename K::template planes<S>{v...}; }, iv);
        const auto maps = std::apply(
            [&](auto... v) { return typename K::maps{v..., out.reason.view()}; }, ov);
        kernel_arguments<K> args{};
        if constexpr (std::is_same_v<kernel_arguments<K>, time_shift>) args.mid_minus_ref_s = dt;
        switch (how.how) {
        case runner::dispatched:
            return dispatched::run<K>(pc, planes, maps, opt, how.set, args);
        case runner::fixed:
            return fixed_tables().run<K>(pc, planes, maps, opt, how.set, args);
        case runner::header_template:
            return kernels::run<K, test_plan>(xsimd::default_arch{}, planes, maps, opt, args);
        case runner::header_runtime:
            return kernels::run<K>(xsimd::default_arch{}, pc, planes, maps, opt, args);
        }
    });
}

template void run<float>(const runner&, kernel, const plan_constants&, const inputs<float>&,
                         outputs&, const pixel_options&, double);
template void run<std::uint16_t>(const runner&, kernel, const plan_constants&,
                                 const inputs<std::uint16_t>&, outputs&, const pixel_options&,
                                 double);

} // namespace kt
