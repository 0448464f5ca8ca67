#pragma once
// Scalar double-precision reference of every pixel kernel (reference_pixels.hpp:
// one pixel at a time, and reference::run<K> for any kernel descriptor), here
// with the whole-frame functions of the library's kernels: same inputs,
// options, outputs and reason rules as the vector kernels; it is what they are
// tested and benchmarked against.
#include "library_kernels.hpp"
#include "reference_pixels.hpp"

namespace dtof::kernels::reference {

template <class Sample>
void ratio_velocity(const frequency_plan& plan, const ratio_planes<Sample>& in,
                    const velocity_maps& out, const pixel_options& opt = {}) {
    reference::run<ratio_velocity_kernel>(plan, in, out, opt);
}

template <class Sample>
void phase_depth(const frequency_plan& plan, const homodyne_planes<Sample>& in,
                 const phase_maps& out, const pixel_options& opt = {}) {
    reference::run<phase_depth_kernel>(plan, in, out, opt);
}

template <class Sample>
void quadrature_velocity(const frequency_plan& plan, const quadrature_planes<Sample>& in,
                         const quadrature_maps& out, const pixel_options& opt = {}) {
    reference::run<quadrature_velocity_kernel>(plan, in, out, opt);
}

template <class Sample>
void corrected_depth(const frequency_plan& plan, const ratio_depth_planes<Sample>& in,
                     const corrected_maps& out, double mid_minus_ref_s,
                     const pixel_options& opt = {}) {
    reference::run<corrected_depth3_kernel>(plan, in, out, opt, time_shift{mid_minus_ref_s});
}

template <class Sample>
void corrected_depth(const frequency_plan& plan, const quadrature_planes<Sample>& in,
                     const corrected_maps& out, double mid_minus_ref_s,
                     const pixel_options& opt = {}) {
    reference::run<corrected_depth4_kernel>(plan, in, out, opt, time_shift{mid_minus_ref_s});
}

} // namespace dtof::kernels::reference
