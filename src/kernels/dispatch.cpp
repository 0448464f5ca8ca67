// Baseline code of the dispatch library: argument checks, the choice of
// instruction set, threads. Compiled without any -m flag, so it runs
// everywhere; it only calls into a per-instruction-set table once that set is
// known to be supported.
#include <dtof/kernels/dispatch.hpp>

#include <array>
#include <string>

#include <dtof/core/error.hpp>
#include <dtof/kernels/detail/prepare.hpp>
#include <dtof/kernels/detail/run_table.hpp>
#include <xsimd/xsimd.hpp>

#include "tables.hpp"

namespace dtof::kernels {

namespace {

struct compiled_entry {
    isa set;
    const detail::isa_table& (*table)();
};

const std::vector<compiled_entry>& compiled() {
    static const std::vector<compiled_entry> list = [] {
        std::vector<compiled_entry> v;
#if DTOF_KERNELS_HAVE_SSE2
        v.push_back({isa::sse2, &detail::table_sse2});
#endif
#if DTOF_KERNELS_HAVE_SSE4_2
        v.push_back({isa::sse4_2, &detail::table_sse4_2});
#endif
#if DTOF_KERNELS_HAVE_AVX2
        v.push_back({isa::avx2, &detail::table_avx2});
#endif
#if DTOF_KERNELS_HAVE_AVX512BW
        v.push_back({isa::avx512bw, &detail::table_avx512bw});
#endif
#if DTOF_KERNELS_HAVE_NATIVE
        v.push_back({isa::native, &detail::table_native});
#endif
        return v;
    }();
    return list;
}

std::string names(const std::vector<isa>& v) {
    std::string s;
    for (isa i : v)
        s += (s.empty() ? "" : ", ") + std::string(isa_name(i));
    return s.empty() ? "none" : s;
}

const detail::isa_table& table_for(std::optional<isa> which) {
    const isa chosen = which ? *which : best_isa();
    for (const auto& e : compiled())
        if (e.set == chosen) {
            if (!cpu_supports(chosen))
                throw domain_error(
                    "dtof::kernels: instruction set " + std::string(isa_name(chosen)) +
                    " is not supported by this CPU (available: " + names(available_isas()) + ")");
            return e.table();
        }
    throw domain_error("dtof::kernels: instruction set " + std::string(isa_name(chosen)) +
                       " is not compiled into this library (compiled: " + names(compiled_isas()) +
                       ")");
}

void run(const detail::isa_table& t, detail::kernel_id id, int sample, const plan_constants& plan,
         const detail::row_job& job, const pixel_options& opt) {
    detail::run_table(t, id, sample == 1, plan, job, opt);
}

template <class Sample>
constexpr int sample_index() {
    return std::is_same_v<Sample, float> ? 0 : 1;
}

} // namespace

std::string_view isa_name(isa i) {
    switch (i) {
    case isa::sse2:
        return "sse2";
    case isa::sse4_2:
        return "sse4_2";
    case isa::avx2:
        return "avx2";
    case isa::avx512bw:
        return "avx512bw";
    case isa::native:
        return "native";
    }
    return "unknown";
}

std::optional<isa> isa_from_name(std::string_view name) {
    for (isa i : {isa::sse2, isa::sse4_2, isa::avx2, isa::avx512bw, isa::native})
        if (isa_name(i) == name) return i;
    return std::nullopt;
}

std::vector<isa> compiled_isas() {
    std::vector<isa> v;
    for (const auto& e : compiled())
        v.push_back(e.set);
    return v;
}

// xsimd 8.1's cpuid reads no OS (XGETBV) state, so the compiler's own check,
// which does, must agree too.
bool cpu_supports(isa i) {
#if defined(__x86_64__) || defined(__i386__)
    const auto a = xsimd::available_architectures();
    switch (i) {
    case isa::sse2:
        return __builtin_cpu_supports("sse2");
    case isa::sse4_2:
        return a.sse4_2 && __builtin_cpu_supports("sse4.2");
    case isa::avx2:
        return a.avx2 && a.fma3_avx2 && __builtin_cpu_supports("avx2") &&
               __builtin_cpu_supports("fma");
    case isa::avx512bw:
        return a.avx512f && a.avx512cd && a.avx512dq && a.avx512bw &&
               __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") &&
               __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
    case isa::native:
        return true;
    }
    return false;
#else
    return i == isa::native;
#endif
}

std::vector<isa> available_isas() {
    std::vector<isa> v;
    for (const auto& e : compiled())
        if (cpu_supports(e.set)) v.push_back(e.set);
    return v;
}

isa best_isa() {
    static const isa best = [] {
        const auto v = available_isas();
        if (v.empty())
            throw domain_error("dtof::kernels: no compiled instruction set runs on this CPU");
        return v.back();
    }();
    return best;
}

namespace dispatched {

#define DTOF_DISPATCH_SIMPLE(kernel, planes, maps, id, make)                                       \
    void kernel(const plan_constants& plan, const planes<float>& in, const maps& out,              \
                const pixel_options& opt, std::optional<isa> which) {                              \
        const auto& t = table_for(which);                                                          \
        detail::check_plan(#kernel, plan);                                                         \
        run(t, id, sample_index<float>(), plan, detail::make(in, out, opt, t.alignment), opt);     \
    }                                                                                              \
    void kernel(const plan_constants& plan, const planes<std::uint16_t>& in, const maps& out,      \
                const pixel_options& opt, std::optional<isa> which) {                              \
        const auto& t = table_for(which);                                                          \
        detail::check_plan(#kernel, plan);                                                         \
        run(t, id, sample_index<std::uint16_t>(), plan, detail::make(in, out, opt, t.alignment),   \
            opt);                                                                                  \
    }

DTOF_DISPATCH_SIMPLE(ratio_velocity, ratio_planes, velocity_maps, detail::kernel_id::ratio,
                     ratio_job)
DTOF_DISPATCH_SIMPLE(phase_depth, homodyne_planes, phase_maps, detail::kernel_id::phase, phase_job)
DTOF_DISPATCH_SIMPLE(quadrature_velocity, quadrature_planes, quadrature_maps,
                     detail::kernel_id::quadrature, quadrature_job)
#undef DTOF_DISPATCH_SIMPLE

#define DTOF_DISPATCH_CORRECTED(planes, id)                                                        \
    void corrected_depth(const plan_constants& plan, const planes<float>& in,                      \
                         const corrected_maps& out, double mid_minus_ref_s,                        \
                         const pixel_options& opt, std::optional<isa> which) {                     \
        const auto& t = table_for(which);                                                          \
        detail::check_plan("corrected_depth", plan);                                               \
        run(t, id, sample_index<float>(), plan,                                                    \
            detail::corrected_job(in, out, mid_minus_ref_s, opt, t.alignment), opt);               \
    }                                                                                              \
    void corrected_depth(const plan_constants& plan, const planes<std::uint16_t>& in,              \
                         const corrected_maps& out, double mid_minus_ref_s,                        \
                         const pixel_options& opt, std::optional<isa> which) {                     \
        const auto& t = table_for(which);                                                          \
        detail::check_plan("corrected_depth", plan);                                               \
        run(t, id, sample_index<std::uint16_t>(), plan,                                            \
            detail::corrected_job(in, out, mid_minus_ref_s, opt, t.alignment), opt);               \
    }

DTOF_DISPATCH_CORRECTED(ratio_depth_planes, detail::kernel_id::corrected3)
DTOF_DISPATCH_CORRECTED(quadrature_planes, detail::kernel_id::corrected4)
#undef DTOF_DISPATCH_CORRECTED

} // namespace dispatched
} // namespace dtof::kernels
