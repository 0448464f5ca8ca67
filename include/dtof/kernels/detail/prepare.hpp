#pragma once
// Checks a kernel call completely before any pixel is touched and flattens it
// into a row_job: every input present and of one size, strides no smaller than
// widths, outputs and mask of the same size, alignment where it was required,
// options in their domain. Errors are dtof::domain_error naming the view.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "../../core/error.hpp"
#include "../../core/view.hpp"
#include "../maps.hpp"
#include "../plan_constants.hpp"
#include "row_loop.hpp"

namespace dtof::kernels::detail {

struct named_input {
    const void* data;
    int width, height;
    std::ptrdiff_t stride;
    std::size_t element_size;
    const char* name;
};
struct named_output {
    image_view<float> view;
    const char* name;
};

template <class Sample>
named_input input(image_view<const Sample> v, const char* name) {
    return {v.data, v.width, v.height, v.row_stride, sizeof(Sample), name};
}

inline void check_aligned(const void* p, std::ptrdiff_t stride, std::size_t element, int height,
                          std::size_t alignment, const std::string& what) {
    const auto address = reinterpret_cast<std::uintptr_t>(p);
    if (address % alignment != 0)
        throw domain_error(what + ": buffer is not aligned to " + std::to_string(alignment) +
                           " bytes, which pixel_options::require_aligned demands");
    if (height > 1 && (static_cast<std::size_t>(stride) * element) % alignment != 0)
        throw domain_error(what + ": row pitch of " +
                           std::to_string(stride * static_cast<std::ptrdiff_t>(element)) +
                           " bytes is not a multiple of the " + std::to_string(alignment) +
                           "-byte alignment that pixel_options::require_aligned demands");
}

/// The job for a kernel `kernel` with the given inputs and outputs.
inline row_job prepare(const char* kernel, const named_input* inputs_begin,
                       const named_input* inputs_end, const named_output* outputs_begin,
                       const named_output* outputs_end, image_view<std::uint8_t> reason,
                       const pixel_options& opt, double mid_minus_ref_s, std::size_t alignment) {
    const std::string k = std::string("dtof::kernels::") + kernel + ": ";
    if (inputs_end - inputs_begin > max_planes || outputs_end - outputs_begin > max_planes)
        throw domain_error(k + "a kernel reads and writes at most " + std::to_string(max_planes) +
                           " planes each");
    row_job job;
    int i = 0;
    for (const named_input* p = inputs_begin; p != inputs_end; ++p) {
        const named_input& in = *p;
        const std::string what = k + "input plane " + in.name;
        if (in.width < 0 || in.height < 0)
            throw domain_error(what + " has a negative size " + std::to_string(in.width) + " x " +
                               std::to_string(in.height));
        if (i == 0) {
            job.width = in.width;
            job.height = in.height;
        } else if (in.width != job.width || in.height != job.height) {
            throw domain_error(what + " is " + std::to_string(in.width) + " x " +
                               std::to_string(in.height) + " but the first input plane is " +
                               std::to_string(job.width) + " x " + std::to_string(job.height));
        }
        if (in.width > 0 && in.height > 0) {
            if (in.data == nullptr) throw domain_error(what + " has a null pixel pointer");
            if (in.stride < in.width)
                throw domain_error(what + ": row stride " + std::to_string(in.stride) +
                                   " elements is smaller than the width " +
                                   std::to_string(in.width));
            if (opt.require_aligned && in.element_size == sizeof(float))
                check_aligned(in.data, in.stride, in.element_size, in.height, alignment, what);
        }
        job.in[i] = in.data;
        job.in_stride[i] = in.stride;
        ++i;
    }
    int o = 0;
    for (const named_output* p = outputs_begin; p != outputs_end; ++p) {
        const named_output& out = *p;
        if (out.view.data != nullptr) {
            const std::string what = k + "output map " + out.name;
            require_size(out.view, job.width, job.height, what);
            if (opt.require_aligned && !out.view.empty())
                check_aligned(out.view.data, out.view.row_stride, sizeof(float), out.view.height,
                              alignment, what);
        }
        job.out[o] = out.view.data;
        job.out_stride[o] = out.view.row_stride;
        ++o;
    }
    if (reason.data != nullptr) {
        require_size(reason, job.width, job.height, k + "reason mask");
        job.reason = reason.data;
        job.reason_stride = reason.row_stride;
    }
    if (opt.saturation_mask.data != nullptr) {
        require_size(opt.saturation_mask, job.width, job.height, k + "saturation mask");
        job.mask = opt.saturation_mask.data;
        job.mask_stride = opt.saturation_mask.row_stride;
    }
    if (!std::isfinite(opt.gain_e_per_dn) || !(opt.gain_e_per_dn > 0.0f))
        throw domain_error(k + "gain_e_per_dn " + std::to_string(opt.gain_e_per_dn) +
                           " must be finite and > 0 electrons per digital number");
    if (!std::isfinite(opt.offset_dn))
        throw domain_error(k + "offset_dn " + std::to_string(opt.offset_dn) + " must be finite");
    if (!(opt.min_magnitude_e >= 0.0f) || std::isinf(opt.min_magnitude_e))
        throw domain_error(k + "min_magnitude_e " + std::to_string(opt.min_magnitude_e) +
                           " must be finite and >= 0 electrons");
    if (!(opt.max_speed_mps > 0.0f))
        throw domain_error(k + "max_speed_mps " + std::to_string(opt.max_speed_mps) +
                           " must be > 0 m/s (infinity for no limit)");
    if (!std::isfinite(mid_minus_ref_s))
        throw domain_error(k + "t_mid - t_ref = " + std::to_string(mid_minus_ref_s) +
                           " s must be finite");
    job.gain = opt.gain_e_per_dn;
    job.offset = opt.offset_dn;
    job.saturation = static_cast<float>(opt.saturation_dn);
    job.min_magnitude = opt.min_magnitude_e / opt.gain_e_per_dn;
    job.max_speed = opt.max_speed_mps;
    job.mid_minus_ref = static_cast<float>(mid_minus_ref_s);
    return job;
}

inline void check_plan(const char* kernel, const plan_constants& p) {
    const std::string k = std::string("dtof::kernels::") + kernel + ": ";
    if (!std::isfinite(p.beat_rad_s) || p.beat_rad_s == 0.0)
        throw domain_error(k + "plan beat D = " + std::to_string(p.beat_rad_s) +
                           " rad/s must be finite and non-zero");
    if (!std::isfinite(p.metres_per_rad) || !(p.metres_per_rad > 0.0))
        throw domain_error(k + "plan c / (2 w_g) = " + std::to_string(p.metres_per_rad) +
                           " m/rad must be > 0");
    if (!std::isfinite(p.exposure_s) || !(p.exposure_s > 0.0))
        throw domain_error(k + "plan exposure " + std::to_string(p.exposure_s) + " s must be > 0");
}

} // namespace dtof::kernels::detail
