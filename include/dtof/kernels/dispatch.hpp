#pragma once
// Run-time dispatch of the pixel kernels (compiled library dtof::kernels_dispatch).
// The library holds one translation unit per instruction set, each compiled
// with its own -m flags; a call runs the best one this CPU supports, or the
// one asked for. Plans are run-time values (plan_constants), as read from a
// capture. Same inputs, outputs, options and checks as pixel_kernels.hpp.
//
// The recipe, for code of your own: instantiate the Arch-templated row
// functions (detail/entry.hpp, or your own kernel templated on Arch) in one
// file per instruction set compiled with that set's flags, keep everything
// else (checks, allocation, threads) in baseline code, and pick a table of
// function pointers from the CPU at run time (src/kernels/ does exactly this).
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "maps.hpp"
#include "plan_constants.hpp"
#include "reason.hpp"
#include "row_pool.hpp"

namespace dtof::kernels {

/// Instruction sets the library may hold. avx2 is AVX2 with FMA; avx512bw is
/// AVX-512 F, CD, DQ and BW; native is the compiler's default on other CPUs.
enum class isa { sse2, sse4_2, avx2, avx512bw, native };

std::string_view isa_name(isa);
/// The isa of a name ("sse2", "sse4_2", "avx2", "avx512bw", "native"), or nullopt.
std::optional<isa> isa_from_name(std::string_view);
/// Instruction sets compiled into the library, lowest first.
std::vector<isa> compiled_isas();
/// Whether this CPU (and OS) can run the instruction set.
bool cpu_supports(isa);
/// Compiled and supported here, lowest first.
std::vector<isa> available_isas();
/// The best available instruction set (the one calls use by default).
isa best_isa();

namespace dispatched {

// `which`: the instruction set to run; nullopt = best_isa(). One that is not
// available throws dtof::domain_error naming the ones that are.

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
