#pragma once
// Four floats at a time for the inner row loops of the alignment and
// denoising stages. GCC at -O2 vectorizes a loop only when it can prove that
// no scalar iterations remain (its "very cheap" cost model: no peeling, no
// run-time alias checks), which a row loop over several arrays rarely
// satisfies; these GCC/Clang vector types (SSE2 on x86-64, NEON on AArch64)
// make the 4-wide code explicit. Rows are padded to a multiple of 4.
#include <cstddef>
#include <cstdint>
#include <cstring>
#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace dtof::detail {

using f32x4 = float __attribute__((vector_size(16)));
using i32x4 = std::int32_t __attribute__((vector_size(16)));

/// n rounded up to a multiple of 4.
constexpr std::size_t round_up_4(std::size_t n) {
    return (n + 3) & ~static_cast<std::size_t>(3);
}

inline f32x4 load4(const float* p) {
    f32x4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
inline void store4(float* p, f32x4 v) {
    std::memcpy(p, &v, sizeof v);
}
inline f32x4 splat4(float a) {
    return f32x4{a, a, a, a};
}
/// Lanes of `a` where `m` is all ones, of `b` where it is zero.
inline f32x4 select4(i32x4 m, f32x4 a, f32x4 b) {
    return reinterpret_cast<f32x4>((m & reinterpret_cast<i32x4>(a)) |
                                   (~m & reinterpret_cast<i32x4>(b)));
}
/// b < a ? b : a and a < b ? b : a lane by lane (one instruction each with SSE:
/// minps and maxps return their second operand unless the first is less, or
/// greater, which is the same rule for NaN too).
inline f32x4 min4(f32x4 a, f32x4 b) {
#if defined(__SSE__)
    return _mm_min_ps(b, a);
#else
    return select4(b < a, b, a);
#endif
}
inline f32x4 max4(f32x4 a, f32x4 b) {
#if defined(__SSE__)
    return _mm_max_ps(b, a);
#else
    return select4(a < b, b, a);
#endif
}

/// exp(-x) for 0 <= x <= 100 (0 beyond x = 87), relative error about 2e-7:
/// the exponent split into a power of two and a remainder |f| <= 1/2 whose
/// 2^f is a Taylor polynomial.
inline f32x4 exp_negative4(f32x4 x) {
    const f32x4 t = x * splat4(-1.44269504088896341f);                // -x log2(e) <= 0
    const i32x4 k = __builtin_convertvector(t - splat4(0.5f), i32x4); // a nearest integer
    const f32x4 y = (t - __builtin_convertvector(k, f32x4)) * splat4(0.693147180559945309f);
    f32x4 p = splat4(1.0f / 720);
    p = p * y + splat4(1.0f / 120);
    p = p * y + splat4(1.0f / 24);
    p = p * y + splat4(1.0f / 6);
    p = p * y + splat4(0.5f);
    p = p * y + splat4(1.0f);
    p = p * y + splat4(1.0f);
    // all bits cleared (0.0f) beyond 87, where 2^k would leave the normal floats
    const i32x4 keep = x < splat4(87.0f);
    return reinterpret_cast<f32x4>((reinterpret_cast<i32x4>(p) + k * (1 << 23)) & keep);
}

} // namespace dtof::detail
