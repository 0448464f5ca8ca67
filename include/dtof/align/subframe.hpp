#pragma once
// Subframe alignment (the paper's Sec. 5, "Subframe Alignment"): one sensor
// takes the heterodyne and homodyne subframes one after another, so a
// laterally moving object sits at different pixels in each, and the
// per-pixel estimators combine readings of different surfaces (velocity
// artifacts at every edge, of the object and of its texture). A dense flow on
// the intensity (A + B) of each subframe against a reference subframe warps
// every plane of that subframe onto the reference grid. Radial motion
// between the subframes is the pixel model's business (estimate/fit.hpp);
// this is the lateral part.
//
// Subframes exposed at the same instant as the reference (the other pixels
// of a checkerboard plane, the other sensor of a dual-sensor rig) see the
// same scene and are left alone.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <thread>

#include "../core/capture.hpp"
#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../core/view.hpp"
#include "consistency.hpp"
#include "flow.hpp"
#include "flow_field.hpp"
#include "intensity.hpp"
#include "warp.hpp"

namespace dtof {

struct alignment_options {
    flow_options flow{};
    /// Drop reference pixels whose forward and backward flow disagree
    /// (occlusions) by more than `consistency_tolerance_px`; costs a second flow.
    bool occlusion_check = true;
    double consistency_tolerance_px = 1.0; ///< [pixels]
};

/// How one subframe maps onto the reference subframe.
struct subframe_alignment {
    flow_field flow;                 ///< reference pixel -> this subframe [pixels]
    image_buffer<std::uint8_t> keep; ///< 1 where the subframe has a source for the reference pixel
    double mean_displacement_px = 0.0; ///< over kept pixels
    double max_displacement_px = 0.0;  ///< over kept pixels
    std::size_t dropped = 0;           ///< reference pixels without a source

    /// A plane of this subframe (A - B, A + B, any per-pixel map) resampled
    /// onto the reference grid; NaN where there is no source.
    image_buffer<float> apply(image_view<const float> plane) const {
        return warp_bilinear(plane, flow, keep.view());
    }
};

/// The identity alignment of a w x h subframe (the same exposure as the reference).
inline subframe_alignment identity_alignment(int w, int h) {
    subframe_alignment a;
    a.flow = flow_field(w, h);
    a.keep = image_buffer<std::uint8_t>(w, h, 1);
    return a;
}

/// Aligns a subframe to the reference from the two subframes' intensity
/// planes A + B [electrons] (NaN where not measured). Throws
/// dtof::domain_error for images of different sizes or bad options.
///
/// `threads` (0: one per core): with two or more and the occlusion check,
/// the forward and the backward flow are computed at once, each by one
/// thread; every result is the same for any thread count.
inline subframe_alignment align_subframe(image_view<const float> reference_intensity,
                                         image_view<const float> moving_intensity,
                                         const alignment_options& options = {}, int threads = 1) {
    require_same_size(reference_intensity, "align_subframe: reference intensity", moving_intensity,
                      "moving intensity");
    if (options.occlusion_check && !(options.consistency_tolerance_px > 0))
        throw domain_error("align_subframe: consistency_tolerance_px = " +
                           std::to_string(options.consistency_tolerance_px) +
                           "; expected > 0 pixels");
    const auto ref = flow_image_of_intensity(reference_intensity);
    const auto mov = flow_image_of_intensity(moving_intensity);
    detail::check_flow_images(ref.view(), mov.view());
    detail::check_flow_options(options.flow);
    // one pyramid per image, for the forward and the backward flow
    const int levels = flow_levels(ref.width, ref.height, options.flow);
    const auto ref_pyramid = build_pyramid(ref.view(), levels);
    const auto mov_pyramid = build_pyramid(mov.view(), levels);
    detail::flow_workspace workspace;
    subframe_alignment a;
    flow_field back;
    if (options.occlusion_check && detail::thread_count(threads) > 1) {
        // the two flows are independent: one on a second thread, each with its own storage
        std::exception_ptr failure;
        {
            std::jthread backward([&] {
                try {
                    back =
                        detail::estimate_flow_on_pyramids(mov_pyramid, ref_pyramid, options.flow);
                } catch (...) {
                    failure = std::current_exception();
                }
            });
            a.flow = detail::estimate_flow_on_pyramids(ref_pyramid, mov_pyramid, options.flow,
                                                       &workspace);
        }
        if (failure) std::rethrow_exception(failure);
    } else {
        a.flow =
            detail::estimate_flow_on_pyramids(ref_pyramid, mov_pyramid, options.flow, &workspace);
        if (options.occlusion_check)
            back = detail::estimate_flow_on_pyramids(mov_pyramid, ref_pyramid, options.flow,
                                                     &workspace);
    }
    const int w = a.flow.width(), h = a.flow.height();
    if (options.occlusion_check) {
        a.keep = consistent_flow_mask(a.flow, back, options.consistency_tolerance_px);
    } else {
        a.keep = image_buffer<std::uint8_t>(w, h, 1);
    }
    std::size_t kept = 0;
    double sum = 0.0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // a source outside the frame is no source either
            if (a.keep(x, y) && !std::isfinite(detail::sample_bilinear_inside(
                                    mov.view(), x + static_cast<double>(a.flow.dx(x, y)),
                                    y + static_cast<double>(a.flow.dy(x, y)))))
                a.keep(x, y) = 0;
            if (!a.keep(x, y)) {
                ++a.dropped;
                continue;
            }
            const double m = a.flow.magnitude(x, y);
            sum += m;
            a.max_displacement_px = std::fmax(a.max_displacement_px, m);
            ++kept;
        }
    a.mean_displacement_px = kept ? sum / static_cast<double>(kept) : 0.0;
    return a;
}

/// The subframe the others are warped onto: the one whose start_s is closest to the
/// capture's reference time (the instant the depth, and the simulator's
/// truth, refer to); the first of equals. Throws dtof::domain_error without subframes.
inline int reference_subframe(const capture_meta& meta) {
    if (meta.subframes.empty())
        throw domain_error("reference_subframe: the capture has no subframes");
    int best = 0;
    for (std::size_t j = 1; j < meta.subframes.size(); ++j)
        if (std::fabs(meta.subframes[j].start_s - meta.reference_time_s) <
            std::fabs(meta.subframes[static_cast<std::size_t>(best)].start_s -
                      meta.reference_time_s))
            best = static_cast<int>(j);
    return best;
}

} // namespace dtof
