#pragma once
// The vector row loop shared by every pixel kernel: load and convert the input
// planes one batch at a time, let the estimator (an "op") compute its outputs
// and failure masks, then write NaN and a reason where the pixel is invalid.
// No branch depends on pixel values: conditions are masks and selects.
//
// The tail of a row (width not a multiple of the batch) is copied into a
// padded local batch and computed by the same vector code, so a pixel's result
// never depends on where its row ends, and nothing past the row is read.
//
// Everything here is a template on the xsimd architecture tag and calls only
// other such templates or compiler builtins: a translation unit built with
// -mavx512bw then emits only symbols no other instruction set shares.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include <xsimd/xsimd.hpp>

#if defined(__SSE2__) || defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

// The per-batch helpers must inline into the row loop (batches live in registers).
// The row loop inlines everything it calls (xsimd's small functions too, which
// GCC otherwise leaves as calls once a loop body is this large).
// DTOF_KERNELS_NO_FORCED_INLINING leaves inlining to the compiler: the same
// code, far quicker to compile under sanitizers, much slower to run.
#if (defined(__GNUC__) || defined(__clang__)) && !defined(DTOF_KERNELS_NO_FORCED_INLINING)
#define DTOF_KERNEL_INLINE inline __attribute__((always_inline))
#define DTOF_KERNEL_FLATTEN __attribute__((flatten))
#else
#define DTOF_KERNEL_INLINE inline
#define DTOF_KERNEL_FLATTEN
#endif

namespace dtof::kernels::detail {

inline constexpr int max_planes = 4;

/// One kernel call, checked and flattened: raw pointers and strides in elements.
struct row_job {
    int width = 0;
    int height = 0;
    const void* in[max_planes] = {};
    std::ptrdiff_t in_stride[max_planes] = {};
    float* out[max_planes] = {}; ///< nullptr: not written
    std::ptrdiff_t out_stride[max_planes] = {};
    std::uint8_t* reason = nullptr;
    std::ptrdiff_t reason_stride = 0;
    const std::uint8_t* mask = nullptr;
    std::ptrdiff_t mask_stride = 0;
    float gain = 1.0f;
    float offset = 0.0f;
    float saturation = 65535.0f; ///< uint16 code at and above which a sample is saturated
    float min_magnitude = 0.0f;  ///< in input units: pixel_options::min_magnitude_e / gain
    float max_speed = __builtin_inff();
    float mid_minus_ref = 0.0f; ///< t_mid - t_ref [s]
};

/// The per-sample constants of the row loop, held by value (see run_rows).
struct sample_params {
    float offset;     ///< subtracted from every sample
    float saturation; ///< uint16 code at and above which a sample is saturated
};

/// Reason codes an op reports for a batch, as small integers in float lanes
/// (selects and adds only: no mask negation, which xsimd leaves as calls).
template <class A>
struct op_codes {
    xsimd::batch<float, A> signal; ///< 0, reason::zero_signal or reason::low_amplitude
    xsimd::batch<float, A> range;  ///< 0 or reason::out_of_range
};

/// The float domain of the kernels, in input units (electrons, or digital numbers
/// after the offset). A tested magnitude below no_signal_below is no signal (its
/// square would leave float's normal range, where the reciprocal estimates are
/// not defined); a float sample beyond largest_sample is treated like a
/// non-finite one (products of two samples would overflow). Both are many
/// orders of magnitude outside any sensor's range; the scalar reference uses
/// the same limits.
inline constexpr float no_signal_below = 1e-15f;
inline constexpr float largest_sample = 1e18f;
/// x * sample_overflow_scale is infinite exactly when |x| exceeds about largest_sample.
inline constexpr float sample_overflow_scale = 3.40282347e38f / largest_sample;

/// zero_signal where the tested magnitude is zero (below no_signal_below), low_amplitude where
/// it is below min.
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> signal_code(const xsimd::batch<float, A>& magnitude,
                                                      float min) {
    using B = xsimd::batch<float, A>;
    return xsimd::select(magnitude < B(no_signal_below), B(1.0f),
                         xsimd::select(magnitude < B(min), B(2.0f), B(0.0f)));
}

/// out_of_range unless `in_range`; never where there is no signal (no estimate at all).
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> range_code(const xsimd::batch_bool<float, A>& in_range,
                                                     const xsimd::batch<float, A>& magnitude) {
    using B = xsimd::batch<float, A>;
    return xsimd::select(in_range | (magnitude < B(no_signal_below)), B(0.0f), B(8.0f));
}

template <class A, class T>
constexpr bool arch_is = std::is_base_of_v<T, A>;

/// N integers widened to float one by one: the fallback for instruction sets
/// without a widening load below.
template <class A, class T>
DTOF_KERNEL_INLINE xsimd::batch<float, A> widen_scalar(const T* p) {
    using B = xsimd::batch<float, A>;
    alignas(64) float buf[B::size];
    for (std::size_t i = 0; i < B::size; ++i)
        buf[i] = static_cast<float>(p[i]);
    return B::load_aligned(buf);
}

/// N uint16 (N = batch size) widened to float, exactly.
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> widen_u16(const std::uint16_t* p) {
    using B = xsimd::batch<float, A>;
#if XSIMD_WITH_AVX512F
    if constexpr (arch_is<A, xsimd::avx512f>) {
        const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
        return B(_mm512_cvtepi32_ps(_mm512_cvtepu16_epi32(v)));
    } else
#endif
#if XSIMD_WITH_AVX2
        if constexpr (arch_is<A, xsimd::avx2>) {
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
        return B(_mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(v)));
    } else
#endif
#if XSIMD_WITH_SSE4_1
        if constexpr (arch_is<A, xsimd::sse4_1> && B::size == 4) {
        const __m128i v = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
        return B(_mm_cvtepi32_ps(_mm_cvtepu16_epi32(v)));
    } else
#endif
#if XSIMD_WITH_SSE2
        if constexpr (arch_is<A, xsimd::sse2> && B::size == 4) {
        const __m128i v = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
        return B(_mm_cvtepi32_ps(_mm_unpacklo_epi16(v, _mm_setzero_si128())));
    } else
#endif
    {
        return widen_scalar<A>(p);
    }
}

/// N uint8 widened to float.
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> widen_u8(const std::uint8_t* p) {
    using B = xsimd::batch<float, A>;
#if XSIMD_WITH_AVX512F
    if constexpr (arch_is<A, xsimd::avx512f>) {
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
        return B(_mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(v)));
    } else
#endif
#if XSIMD_WITH_AVX2
        if constexpr (arch_is<A, xsimd::avx2>) {
        const __m128i v = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
        return B(_mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(v)));
    } else
#endif
#if XSIMD_WITH_SSE2
        if constexpr (arch_is<A, xsimd::sse2> && B::size == 4) {
        int word;
        std::memcpy(&word, p, 4);
        const __m128i z = _mm_setzero_si128();
        const __m128i v = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(word), z), z);
        return B(_mm_cvtepi32_ps(v));
    } else
#endif
    {
        return widen_scalar<A>(p);
    }
}

/// Small non-negative integer floats (reason codes, 0..255) narrowed to uint8.
template <class A>
DTOF_KERNEL_INLINE void narrow_store_u8(xsimd::batch<float, A> b, std::uint8_t* p) {
    using B = xsimd::batch<float, A>;
#if XSIMD_WITH_AVX512F
    if constexpr (arch_is<A, xsimd::avx512f>) {
        const __m512i i = _mm512_cvttps_epi32(b);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm512_cvtepi32_epi8(i));
    } else
#endif
#if XSIMD_WITH_AVX2
        if constexpr (arch_is<A, xsimd::avx2>) {
        const __m256i i = _mm256_cvttps_epi32(b);
        const __m128i w =
            _mm_packs_epi32(_mm256_castsi256_si128(i), _mm256_extracti128_si256(i, 1));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(p), _mm_packus_epi16(w, w));
    } else
#endif
#if XSIMD_WITH_SSE2
        if constexpr (arch_is<A, xsimd::sse2> && B::size == 4) {
        const __m128i i = _mm_cvttps_epi32(b);
        const __m128i w = _mm_packs_epi32(i, i);
        const int word = _mm_cvtsi128_si32(_mm_packus_epi16(w, w));
        std::memcpy(p, &word, 4);
    } else
#endif
    {
        alignas(64) float buf[B::size];
        b.store_aligned(buf);
        for (std::size_t i = 0; i < B::size; ++i)
            p[i] = static_cast<std::uint8_t>(buf[i]);
    }
}

template <class A, bool Aligned>
DTOF_KERNEL_INLINE xsimd::batch<float, A> load_f32(const float* p) {
    if constexpr (Aligned)
        return xsimd::batch<float, A>::load_aligned(p);
    else
        return xsimd::batch<float, A>::load_unaligned(p);
}

template <class A, bool Aligned>
DTOF_KERNEL_INLINE void store_f32(xsimd::batch<float, A> b, float* p) {
    if constexpr (Aligned)
        b.store_aligned(p);
    else
        b.store_unaligned(p);
}

/// One batch at column x of rows src[], dst[] (null dst: not written), mask, reason.
template <class A, class Sample, bool Aligned, class Op>
DTOF_KERNEL_INLINE void process_batch(const Op& op, const sample_params& sp,
                                      const Sample* const* src, const std::uint8_t* mask,
                                      float* const* dst, std::uint8_t* reason_dst, int x) {
    using B = xsimd::batch<float, A>;
    constexpr int NI = Op::inputs, NO = Op::outputs;
    const B offset(sp.offset), zero(0.0f);
    B in[NI];
    B saturated = zero; // reason code 4
    B largest = zero;   // uint16: the largest sample, compared once with the saturation code
    B finite = zero;    // float: sum of (s - s), 0 unless an input is NaN, infinite or too large
    for (int i = 0; i < NI; ++i) {
        B raw;
        if constexpr (std::is_same_v<Sample, std::uint16_t>) {
            raw = widen_u16<A>(src[i] + x);
            largest = xsimd::max(largest, raw);
        } else {
            raw = load_f32<A, Aligned>(src[i] + x);
            const B scaled = raw * B(sample_overflow_scale); // infinite beyond largest_sample
            finite = finite + (scaled - scaled);
        }
        in[i] = raw - offset; // the ops apply the gain where it matters
    }
    if constexpr (std::is_same_v<Sample, std::uint16_t>)
        saturated = xsimd::select(largest >= B(sp.saturation), B(4.0f), zero);
    if (mask)
        saturated =
            xsimd::max(saturated, xsimd::select(widen_u8<A>(mask + x) == zero, zero, B(4.0f)));

    B out[NO];
    op_codes<A> c{zero, zero};
    op(in, out, c);
    // A non-finite input makes the estimate meaningless, not out of range.
    const auto all_finite = finite == zero;
    const B code = c.signal + saturated + xsimd::select(all_finite, c.range, B(16.0f));
    const auto valid = code == zero;
    const B nan(__builtin_nanf(""));
    for (int o = 0; o < NO; ++o)
        if (dst[o]) store_f32<A, Aligned>(xsimd::select(valid, out[o], nan), dst[o] + x);
    if (reason_dst) narrow_store_u8<A>(code, reason_dst + x);
}

/// Rows [y0, y1) of a job.
template <class A, class Sample, bool Aligned, class Op>
DTOF_KERNEL_FLATTEN void run_rows(const Op& op_in, const row_job& job, int y0, int y1) {
    using B = xsimd::batch<float, A>;
    constexpr int N = static_cast<int>(B::size);
    constexpr int NI = Op::inputs, NO = Op::outputs;
    // Local copies of every constant: the outputs are float pointers, so a
    // constant read through a reference would be reloaded after every store.
    const Op op = op_in;
    const sample_params sp{job.offset, job.saturation};
    const int width = job.width;
    for (int y = y0; y < y1; ++y) {
        const Sample* src_row[NI];
        float* dst_row[NO];
        for (int i = 0; i < NI; ++i)
            src_row[i] = static_cast<const Sample*>(job.in[i]) + y * job.in_stride[i];
        for (int o = 0; o < NO; ++o)
            dst_row[o] = job.out[o] ? job.out[o] + y * job.out_stride[o] : nullptr;
        std::uint8_t* reason_row = job.reason ? job.reason + y * job.reason_stride : nullptr;
        const std::uint8_t* mask_row = job.mask ? job.mask + y * job.mask_stride : nullptr;

        int x = 0;
        for (; x + N <= width; x += N)
            process_batch<A, Sample, Aligned>(op, sp, src_row, mask_row, dst_row, reason_row, x);
        const int rest = width - x;
        if (rest <= 0) continue;
        // Tail: pad to a whole batch (benign values), compute, copy back `rest` pixels.
        alignas(64) Sample in_buf[NI][N];
        alignas(64) float out_buf[NO][N];
        alignas(64) std::uint8_t mask_buf[N];
        alignas(64) std::uint8_t reason_buf[N];
        const Sample* src[NI];
        float* dst[NO];
        for (int i = 0; i < NI; ++i) {
            for (int k = 0; k < N; ++k)
                in_buf[i][k] = k < rest ? src_row[i][x + k] : Sample(1);
            src[i] = in_buf[i];
        }
        for (int k = 0; k < N; ++k)
            mask_buf[k] = (mask_row && k < rest) ? mask_row[x + k] : 0;
        for (int o = 0; o < NO; ++o)
            dst[o] = out_buf[o];
        process_batch<A, Sample, true>(op, sp, src, mask_row ? mask_buf : nullptr, dst, reason_buf,
                                       0);
        for (int o = 0; o < NO; ++o)
            if (dst_row[o])
                for (int k = 0; k < rest; ++k)
                    dst_row[o][x + k] = out_buf[o][k];
        if (reason_row)
            for (int k = 0; k < rest; ++k)
                reason_row[x + k] = reason_buf[k];
    }
}

} // namespace dtof::kernels::detail
