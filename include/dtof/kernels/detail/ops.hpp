#pragma once
// The estimators of the pixel kernels on one batch of pixels, in float32
// (model.md: "The ratio and its exact inversion", "Depth, amplitude and
// velocity-corrected depth", "Better than the paper: quadrature velocity").
// Constants come from a plan (folded when it is a template argument).
//
// Float formulations, chosen for few divisions (each a reciprocal estimate and
// a Newton step, see reciprocal()):
//   the exact inversion dw = -r D / (1 - r) = D q with q = r / (r - 1), and
//   q = h / (h - m) for r = h / m, q = n / (n - |M|^2) for the quadrature
//   ratio r = n / |M|^2, n = Re(H conj M); "r >= 1" is (h - m) m >= 0, or n >= |M|^2.
//   v = dw c / (2 w_g). The phase is atan2(-m90, m0) by an octant reduction and
//   a degree-15 odd polynomial (max error about 1.8e-7 rad in float), one reciprocal;
//   sinc(y) is a degree-10 even polynomial on the first lobe |y| <= pi.
// The inputs arrive offset-corrected but not scaled by the gain (electrons =
// gain (dn - offset), gain > 0): ratios and phases do not depend on it, so only
// magnitudes are scaled, and thresholds are compared in input units.
// Phases are wrapped with a two-part 2 pi so the wrap adds no more than an ulp.
#include <xsimd/xsimd.hpp>

#include "row_loop.hpp"

namespace dtof::kernels::detail {

// 2 pi = two_pi_hi + two_pi_lo, two_pi_hi the float nearest 2 pi.
inline constexpr float two_pi_hi = 6.28318548202514648f;
inline constexpr float two_pi_lo = -1.7484555314695172e-7f;
inline constexpr float inv_two_pi = 0.159154943091895336f;

inline constexpr float pi_f = 3.14159274101257324f;
inline constexpr float half_pi_f = 1.57079637050628662f;

/// 1 / x within about 2 ulp: the hardware estimate (12 or 14 bits) refined by one
/// Newton step. Three pipelined instructions, where a division holds the divider
/// for several cycles and the kernels would otherwise queue on it. NaN for x = 0
/// or infinite; every caller masks those pixels.
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> reciprocal(const xsimd::batch<float, A>& x) {
    using B = xsimd::batch<float, A>;
    if constexpr (arch_is<A, xsimd::sse2> || arch_is<A, xsimd::avx> || arch_is<A, xsimd::avx512f>) {
        const B r = xsimd::reciprocal(x);
        return xsimd::fma(r, xsimd::fnma(x, r, B(1.0f)), r);
    } else {
        return B(1.0f) / x;
    }
}

/// |(x, y)| for the sample magnitudes of a sensor (no overflow below 1e19 e,
/// far beyond any full well); xsimd::hypot's rescaling costs a division.
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> magnitude(const xsimd::batch<float, A>& x,
                                                    const xsimd::batch<float, A>& y) {
    return xsimd::sqrt(xsimd::fma(x, x, y * y));
}

/// atan2(-m90, m0) in [-pi, pi]. At m0 = m90 = 0 the result is NaN: every op
/// reports such a pixel as zero_signal, and its outputs are NaN anyway (the
/// guard of atan2(0, 0) is the reason mask, not a select here).
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> midpoint_phase(const xsimd::batch<float, A>& m0,
                                                         const xsimd::batch<float, A>& m90) {
    using B = xsimd::batch<float, A>;
    const B ax = xsimd::abs(m0), ay = xsimd::abs(m90);
    const B big = xsimd::max(ax, ay), small = xsimd::min(ax, ay);
    const B t = small * reciprocal<A>(big); // in [0, 1]
    const B u = t * t;
    // atan(t) / t as a polynomial in t^2, fitted on [0, 1] (max error 1.8e-7 rad in float)
    B p = B(-4.780219868e-03f);
    p = xsimd::fma(p, u, B(2.455631830e-02f));
    p = xsimd::fma(p, u, B(-5.990363657e-02f));
    p = xsimd::fma(p, u, B(9.942688048e-02f));
    p = xsimd::fma(p, u, B(-1.402939558e-01f));
    p = xsimd::fma(p, u, B(1.997137219e-01f));
    p = xsimd::fma(p, u, B(-3.333209455e-01f));
    p = xsimd::fma(p, u, B(9.999999404e-01f));
    B a = p * t;
    a = xsimd::select(ay > ax, B(half_pi_f) - a, a);
    a = xsimd::select(m0 < B(0.0f), B(pi_f) - a, a);
    return xsimd::select(m90 > B(0.0f), -a, a); // y = -m90 < 0
}

/// A phase in (-pi, pi] moved into [0, 2 pi).
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> wrap_principal(const xsimd::batch<float, A>& phi) {
    using B = xsimd::batch<float, A>;
    const B up = (phi + B(two_pi_hi)) + B(two_pi_lo);
    const B p = xsimd::select(phi < B(0.0f), up, phi) + B(0.0f); // + 0 turns -0 into +0
    return xsimd::select(p >= B(two_pi_hi), B(0.0f), p);
}

/// Any phase moved into [0, 2 pi): x - 2 pi floor(x / 2 pi) with a two-part 2 pi;
/// a result rounded to just outside the interval is the same angle as its end.
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> wrap_any(const xsimd::batch<float, A>& phi) {
    using B = xsimd::batch<float, A>;
    const B k = xsimd::floor(phi * B(inv_two_pi));
    const B p =
        xsimd::max(xsimd::fnma(k, B(two_pi_lo), xsimd::fnma(k, B(two_pi_hi), phi)), B(0.0f));
    return xsimd::select(p >= B(two_pi_hi), B(0.0f), p);
}

/// sin(y) / y for |y| <= pi: a polynomial in y^2 fitted on the first lobe
/// (fit error 1.1e-7 with these float coefficients; float evaluation 1.9e-7 absolute).
template <class A>
DTOF_KERNEL_INLINE xsimd::batch<float, A> sinc(const xsimd::batch<float, A>& y) {
    using B = xsimd::batch<float, A>;
    const B u = y * y;
    B p = B(-2.070215110e-08f);
    p = xsimd::fma(p, u, B(2.708930197e-06f));
    p = xsimd::fma(p, u, B(-1.981771638e-04f));
    p = xsimd::fma(p, u, B(8.332794532e-03f));
    p = xsimd::fma(p, u, B(-1.666662097e-01f));
    return xsimd::fma(p, u, B(9.999999404e-01f));
}

/// (a) heterodyne h, homodyne m -> velocity.
template <class C>
struct ratio_op {
    static constexpr int inputs = 2, outputs = 1;
    C c;
    float min_magnitude, max_speed; // min_magnitude in input units (electrons / gain)

    template <class A>
    DTOF_KERNEL_INLINE void operator()(const xsimd::batch<float, A> (&in)[2],
                                       xsimd::batch<float, A> (&out)[1], op_codes<A>& f) const {
        using B = xsimd::batch<float, A>;
        const B& h = in[0];
        const B& m = in[1];
        const B mag = xsimd::abs(m);
        const B d = h - m;
        const B v = B(c.velocity_scale) * (h * reciprocal<A>(d)); // q = r / (r - 1) = h / (h - m)
        f.signal = signal_code<A>(mag, min_magnitude);
        // r < 1 is (h - m) m < 0
        f.range = range_code<A>((d * m < B(0.0f)) & (xsimd::abs(v) <= B(max_speed)), mag);
        out[0] = v;
    }
};

/// (b) homodyne m0, m90 -> phase, depth, magnitude.
template <class C>
struct phase_op {
    static constexpr int inputs = 2, outputs = 3;
    C c;
    float min_magnitude, gain;

    template <class A>
    DTOF_KERNEL_INLINE void operator()(const xsimd::batch<float, A> (&in)[2],
                                       xsimd::batch<float, A> (&out)[3], op_codes<A>& f) const {
        using B = xsimd::batch<float, A>;
        const B mag = magnitude<A>(in[0], in[1]);
        f.signal = signal_code<A>(mag, min_magnitude);
        const B phase = wrap_principal<A>(midpoint_phase<A>(in[0], in[1]));
        out[0] = phase;
        out[1] = phase * B(c.metres_per_rad);
        out[2] = mag * B(gain);
    }
};

/// (c) h0, h90, m0, m90 -> velocity (r = Re(H conj M) / |M|^2), phase, depth, |M|.
template <class C>
struct quadrature_op {
    static constexpr int inputs = 4, outputs = 4;
    C c;
    float min_magnitude, max_speed, gain;

    template <class A>
    DTOF_KERNEL_INLINE void operator()(const xsimd::batch<float, A> (&in)[4],
                                       xsimd::batch<float, A> (&out)[4], op_codes<A>& f) const {
        using B = xsimd::batch<float, A>;
        const B &h0 = in[0], &h90 = in[1], &m0 = in[2], &m90 = in[3];
        const B mm = xsimd::fma(m0, m0, m90 * m90);
        const B mag = xsimd::sqrt(mm);
        const B n = xsimd::fma(h0, m0, h90 * m90);
        const B d = n - mm;
        const B v =
            B(c.velocity_scale) * (n * reciprocal<A>(d)); // q = r / (r - 1) = n / (n - |M|^2)
        f.signal = signal_code<A>(mag, min_magnitude);
        f.range =
            range_code<A>((d < B(0.0f)) & (xsimd::abs(v) <= B(max_speed)), mag); // r < 1: n < |M|^2
        const B phase = wrap_principal<A>(midpoint_phase<A>(m0, m90));
        out[0] = v;
        out[1] = phase;
        out[2] = phase * B(c.metres_per_rad);
        out[3] = mag * B(gain);
    }
};

/// (d) velocity-corrected depth. Quadrature = false: h0, m0, m90 with r = h0 / m0;
/// true: h0, h90, m0, m90 with the quadrature ratio. Outputs velocity, phase and
/// depth at t_ref, amplitude |M| / (T sinc(dw T / 2) / 2).
template <class C, bool Quadrature>
struct corrected_op {
    static constexpr int inputs = Quadrature ? 4 : 3, outputs = 4;
    C c;
    float min_magnitude, max_speed, mid_minus_ref, gain;

    template <class A>
    DTOF_KERNEL_INLINE void operator()(const xsimd::batch<float, A> (&in)[inputs],
                                       xsimd::batch<float, A> (&out)[4], op_codes<A>& f) const {
        using B = xsimd::batch<float, A>;
        B q, m0, m90, mag, tested;
        xsimd::batch_bool<float, A> below_pole; // r < 1
        if constexpr (Quadrature) {
            const B &h0 = in[0], &h90 = in[1];
            m0 = in[2];
            m90 = in[3];
            const B mm = xsimd::fma(m0, m0, m90 * m90);
            mag = tested = xsimd::sqrt(mm);
            const B n = xsimd::fma(h0, m0, h90 * m90);
            const B d = n - mm;
            q = n * reciprocal<A>(d);
            below_pole = d < B(0.0f);
        } else {
            const B& h0 = in[0];
            m0 = in[1];
            m90 = in[2];
            mag = magnitude<A>(m0, m90);
            tested = xsimd::abs(m0);
            const B d = h0 - m0;
            q = h0 * reciprocal<A>(d);
            below_pole = d * m0 < B(0.0f);
        }
        const B dw = B(c.beat) * q;
        const B v = B(c.velocity_scale) * q;
        const B y = dw * B(c.half_exposure);
        f.signal = signal_code<A>(tested, min_magnitude);
        // Beyond |dw T / 2| = pi the magnitude no longer inverts (the sinc changes sign).
        f.range = range_code<A>(
            below_pole & (xsimd::abs(v) <= B(max_speed)) & (xsimd::abs(y) < B(pi_f)), tested);
        const B s = sinc<A>(y);
        const B phase = wrap_any<A>(xsimd::fma(dw, B(mid_minus_ref), midpoint_phase<A>(m0, m90)));
        out[0] = v;
        out[1] = phase;
        out[2] = phase * B(c.metres_per_rad);
        out[3] = mag * (B(gain) * B(c.two_over_exposure)) * reciprocal<A>(s);
    }
};

} // namespace dtof::kernels::detail
