#pragma once
// Run-time dispatch of the pixel kernels (compiled library dtof::kernels_dispatch).
// The library holds one translation unit per instruction set of isas.def the
// compiler can target, each compiled with its own flags; a call runs the best
// one this CPU supports, or the one asked for. Plans are run-time values
// (plan_constants), as read from a capture. Same inputs, outputs, options and
// checks as pixel_kernels.hpp.
//
// Any kernel of library_kernels runs as dispatched::run<K>(plan, in, out, opt,
// which[, args]); the named functions below are the same calls. For kernels of
// your own, build a dispatcher of your own list the same way (dispatcher.hpp).
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "dispatcher.hpp"
#include "isa.hpp"
#include "library_kernels.hpp"
#include "maps.hpp"
#include "plan_constants.hpp"
#include "reason.hpp"
#include "row_pool.hpp"

namespace dtof::kernels {

/// The dispatcher of the library's kernels: the instruction sets compiled into
/// dtof::kernels_dispatch (compiled_isas()).
const dispatcher<library_kernels>& library_dispatcher();

namespace dispatched {

// `which`: the instruction set to run; nullopt = best_isa(). One that is not
// available throws dtof::domain_error naming the ones that are.

/// Kernel K of library_kernels.
template <class K, class Planes>
void run(const plan_constants& plan, const Planes& in, const typename K::maps& out,
         const pixel_options& opt = {}, std::optional<isa> which = std::nullopt,
         const kernel_arguments<K>& args = {}) {
    library_dispatcher().run<K>(plan, in, out, opt, which, args);
}

// The library's kernels by name, float32 and uint16 input (defined in dispatch.cpp).

void ratio_velocity(const plan_constants&, const ratio_planes<float>&, const velocity_maps&,
                    const pixel_options& = {}, std::optional<isa> which = std::nullopt);
void ratio_velocity(const plan_constants&, const ratio_planes<std::uint16_t>&, const velocity_maps&,
                    const pixel_options& = {}, std::optional<isa> which = std::nullopt);

void phase_depth(const plan_constants&, const homodyne_planes<float>&, const phase_maps&,
                 const pixel_options& = {}, std::optional<isa> which = std::nullopt);
void phase_depth(const plan_constants&, const homodyne_planes<std::uint16_t>&, const phase_maps&,
                 const pixel_options& = {}, std::optional<isa> which = std::nullopt);

void quadrature_velocity(const plan_constants&, const quadrature_planes<float>&,
                         const quadrature_maps&, const pixel_options& = {},
                         std::optional<isa> which = std::nullopt);
void quadrature_velocity(const plan_constants&, const quadrature_planes<std::uint16_t>&,
                         const quadrature_maps&, const pixel_options& = {},
                         std::optional<isa> which = std::nullopt);

/// mid_minus_ref_s = t_mid - t_ref [s].
void corrected_depth(const plan_constants&, const ratio_depth_planes<float>&, const corrected_maps&,
                     double mid_minus_ref_s, const pixel_options& = {},
                     std::optional<isa> which = std::nullopt);
void corrected_depth(const plan_constants&, const ratio_depth_planes<std::uint16_t>&,
                     const corrected_maps&, double mid_minus_ref_s, const pixel_options& = {},
                     std::optional<isa> which = std::nullopt);
void corrected_depth(const plan_constants&, const quadrature_planes<float>&, const corrected_maps&,
                     double mid_minus_ref_s, const pixel_options& = {},
                     std::optional<isa> which = std::nullopt);
void corrected_depth(const plan_constants&, const quadrature_planes<std::uint16_t>&,
                     const corrected_maps&, double mid_minus_ref_s, const pixel_options& = {},
                     std::optional<isa> which = std::nullopt);

} // namespace dispatched
} // namespace dtof::kernels
