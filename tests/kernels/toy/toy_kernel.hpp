#pragma once
// A kernel of a user's own, written against the public extension points only
// (dtof/kernels/kernel.hpp): the difference and the sum of two planes, scaled
// by the gain, with pixels whose sum is below min_magnitude_e low_amplitude.
#include <array>
#include <string_view>

#include <dtof/kernels/kernel.hpp>
#include <dtof/kernels/reason.hpp>
#include <dtof/kernels/reference_pixels.hpp>
#include <xsimd/xsimd.hpp>

namespace toy {

template <class S>
struct pair_planes {
    dtof::image_view<const S> a, b;
};
struct pair_maps {
    dtof::image_view<float> difference, sum;
    dtof::image_view<std::uint8_t> reason;
};

template <class C>
struct pair_op {
    static constexpr int inputs = 2, outputs = 2;
    float gain, min_sum; // min_sum in input units

    template <class A>
    void operator()(const xsimd::batch<float, A> (&in)[2], xsimd::batch<float, A> (&out)[2],
                    dtof::kernels::op_codes<A>& f) const {
        using B = xsimd::batch<float, A>;
        const B sum = in[0] + in[1];
        f.signal = xsimd::select(sum < B(min_sum), B(float(dtof::kernels::reason::low_amplitude)),
                                 B(0.0f));
        out[0] = (in[0] - in[1]) * B(gain);
        out[1] = sum * B(gain);
    }
};

struct pair_kernel {
    static constexpr std::string_view name = "toy_pair";
    template <class S>
    using planes = pair_planes<S>;
    using maps = pair_maps;
    static constexpr std::array<const char*, 2> input_names{"a", "b"};
    static constexpr std::array<const char*, 2> output_names{"difference", "sum"};
    template <class S>
    static constexpr std::array<dtof::image_view<const S>, 2> inputs(const planes<S>& p) {
        return {p.a, p.b};
    }
    static constexpr std::array<dtof::image_view<float>, 2> outputs(const maps& m) {
        return {m.difference, m.sum};
    }
    template <class C>
    static constexpr pair_op<C> make_op(const C&, const dtof::kernels::row_job& job) {
        return {job.gain, job.min_magnitude};
    }
    template <class S>
    static dtof::kernels::reference::pixel_result
    reference(const dtof::frequency_plan&, const std::array<S, 2>& s, bool masked,
              const dtof::kernels::pixel_options& opt, dtof::kernels::no_arguments) {
        const dtof::kernels::reference::samples<S, 2> e({s[0], s[1]}, masked, opt);
        dtof::kernels::reference::pixel_result p;
        p.velocity = e.e[0] - e.e[1];
        p.magnitude = e.e[0] + e.e[1];
        const bool low = p.magnitude < opt.min_magnitude_e;
        p.reason = dtof::kernels::reference::combine(false, low, e.saturated, false, e.not_finite);
        return p;
    }
    using result = dtof::kernels::reference::pixel_result;
    static constexpr std::array<double result::*, 2> reference_outputs{&result::velocity,
                                                                       &result::magnitude};
};

using toy_kernels = dtof::kernels::kernel_list<pair_kernel>;

} // namespace toy
