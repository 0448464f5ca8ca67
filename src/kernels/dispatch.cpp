// Baseline code of the dispatch library: the CPU checks, the choice of
// instruction set, the library's dispatcher. Compiled without any -m flag, so
// it runs everywhere; it only calls into a per-instruction-set table once that
// set is known to be supported.
#include <dtof/kernels/dispatch.hpp>

#include <string>

#include <dtof/core/error.hpp>
#include <xsimd/xsimd.hpp>

namespace dtof::kernels {

namespace {

std::string names(const std::vector<isa>& v) {
    std::string s;
    for (isa i : v)
        s += (s.empty() ? "" : ", ") + std::string(isa_name(i));
    return s.empty() ? "none" : s;
}

} // namespace

namespace detail {
void throw_isa_unavailable(isa chosen, const std::vector<isa>& compiled) {
    for (isa i : compiled)
        if (i == chosen)
            throw domain_error(
                "dtof::kernels: instruction set " + std::string(isa_name(chosen)) +
                " is not supported by this CPU (available: " + names(available_isas()) + ")");
    throw domain_error("dtof::kernels: instruction set " + std::string(isa_name(chosen)) +
                       " is not compiled into this library (compiled: " + names(compiled) + ")");
}
} // namespace detail

// The library's tables: one per instruction set CMake compiled (isa_unit.cpp).
const dispatcher<library_kernels>& library_dispatcher() {
    static const auto d = dispatcher<library_kernels>::of<isa_units>();
    return d;
}

std::string_view isa_name(isa i) {
    switch (i) {
#define DTOF_ISA(id, processor, flags, arch, check)                                                \
    case isa::id:                                                                                  \
        return #id;
#include <dtof/kernels/isas.def>
#undef DTOF_ISA
    }
    return "unknown";
}

std::optional<isa> isa_from_name(std::string_view name) {
    std::optional<isa> found;
    for_each_isa(all_isas{}, [&]<class I>() {
        if (I::name == name) found = I::value;
    });
    return found;
}

std::vector<isa> compiled_isas() { return library_dispatcher().isas(); }

// xsimd 8.1's cpuid reads no OS (XGETBV) state, so the compiler's own check,
// which does, must agree too (isas.def writes both).
#if defined(__x86_64__) || defined(__i386__)
#define DTOF_CPU_HAS(feature) __builtin_cpu_supports(feature)
#else
#define DTOF_CPU_HAS(feature) false
#endif
bool cpu_supports(isa i) {
    [[maybe_unused]] const auto cpu = xsimd::available_architectures();
    switch (i) {
#define DTOF_ISA(id, processor, flags, arch, check)                                                \
    case isa::id:                                                                                  \
        return check;
#include <dtof/kernels/isas.def>
#undef DTOF_ISA
    }
    return false;
}
#undef DTOF_CPU_HAS

std::vector<isa> available_isas() { return library_dispatcher().available(); }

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

#define DTOF_DISPATCH_NAMED(function, kernel, planes, maps)                                        \
    void function(const plan_constants& plan, const planes<float>& in, const maps& out,           \
                  const pixel_options& opt, std::optional<isa> which) {                            \
        run<kernel>(plan, in, out, opt, which);                                                    \
    }                                                                                              \
    void function(const plan_constants& plan, const planes<std::uint16_t>& in, const maps& out,   \
                  const pixel_options& opt, std::optional<isa> which) {                            \
        run<kernel>(plan, in, out, opt, which);                                                    \
    }
DTOF_DISPATCH_NAMED(ratio_velocity, ratio_velocity_kernel, ratio_planes, velocity_maps)
DTOF_DISPATCH_NAMED(phase_depth, phase_depth_kernel, homodyne_planes, phase_maps)
DTOF_DISPATCH_NAMED(quadrature_velocity, quadrature_velocity_kernel, quadrature_planes,
                    quadrature_maps)
#undef DTOF_DISPATCH_NAMED

#define DTOF_DISPATCH_CORRECTED(kernel, planes)                                                    \
    void corrected_depth(const plan_constants& plan, const planes<float>& in,                      \
                         const corrected_maps& out, double mid_minus_ref_s,                        \
                         const pixel_options& opt, std::optional<isa> which) {                     \
        run<kernel>(plan, in, out, opt, which, time_shift{mid_minus_ref_s});                       \
    }                                                                                              \
    void corrected_depth(const plan_constants& plan, const planes<std::uint16_t>& in,              \
                         const corrected_maps& out, double mid_minus_ref_s,                        \
                         const pixel_options& opt, std::optional<isa> which) {                     \
        run<kernel>(plan, in, out, opt, which, time_shift{mid_minus_ref_s});                       \
    }
DTOF_DISPATCH_CORRECTED(corrected_depth3_kernel, ratio_depth_planes)
DTOF_DISPATCH_CORRECTED(corrected_depth4_kernel, quadrature_planes)
#undef DTOF_DISPATCH_CORRECTED

} // namespace dispatched
} // namespace dtof::kernels
