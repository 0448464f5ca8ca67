#pragma once
// The instruction sets of the pixel kernels, from the one list isas.def: the
// isa enumeration, a descriptor type per set (isas::sse2, isas::avx2, ...:
// name, xsimd architecture, compiler flags) and type lists of them. The
// functions that look at the CPU are in the compiled dispatch library
// (dtof::kernels_dispatch), so no translation unit built with wider flags
// ever holds a copy of them.
#include <cstddef>
#include <optional>
#include <string_view>
#include <type_traits>
#include <vector>

#include <xsimd/xsimd.hpp>

namespace dtof::kernels {

/// Instruction sets the library knows (isas.def), lowest first. avx2 is AVX2
/// with FMA; avx512bw is AVX-512 F, CD, DQ and BW; native is the compiler's
/// default on processors none of the others is for.
enum class isa : int {
#define DTOF_ISA(id, processor, flags, arch, check) id,
#include "isas.def"
#undef DTOF_ISA
};

/// A list of instruction-set descriptors.
template <class... I>
struct isa_list {
    static constexpr std::size_t size = sizeof...(I);
};

namespace isas {
/// One descriptor per line of isas.def: `value` (the enumerator), `name`,
/// `flags` (what CMake compiles its translation units with) and `arch` (the
/// xsimd architecture tag the kernels are instantiated on).
#define DTOF_ISA(id, processor, flags_, arch_, check)                                              \
    struct id {                                                                                    \
        static constexpr kernels::isa value = kernels::isa::id;                                    \
        static constexpr std::string_view name = #id;                                              \
        static constexpr std::string_view processor_family = #processor;                           \
        static constexpr std::string_view flags = flags_;                                          \
        using arch = arch_;                                                                        \
    };
#include "isas.def"
#undef DTOF_ISA
} // namespace isas

namespace detail {
template <class L>
struct drop_first;
template <class First, class... I>
struct drop_first<isa_list<First, I...>> {
    using type = isa_list<I...>;
};
} // namespace detail

/// Every instruction set of isas.def, in its order.
using all_isas = typename detail::drop_first<isa_list<void
#define DTOF_ISA(id, processor, flags, arch, check) , isas::id
#include "isas.def"
#undef DTOF_ISA
                                                      >>::type;

/// Calls f.template operator()<I>() for every descriptor I of the list, in order.
template <class... I, class F>
constexpr void for_each_isa(isa_list<I...>, F&& f) {
    (f.template operator()<I>(), ...);
}

std::string_view isa_name(isa);
/// The isa of a name ("sse2", "sse4_2", "avx2", "avx512bw", "native"), or nullopt.
std::optional<isa> isa_from_name(std::string_view);
/// Instruction sets compiled into the dispatch library, lowest first.
std::vector<isa> compiled_isas();
/// Whether this CPU (and OS) can run the instruction set.
bool cpu_supports(isa);
/// Compiled and supported here, lowest first.
std::vector<isa> available_isas();
/// The best available instruction set (the one calls use by default).
isa best_isa();

} // namespace dtof::kernels

/// In a target given per-instruction-set sources by dtof_add_isa_sources (CMake),
/// dtof::kernels::isa_units is the list of the sets it compiled, lowest first.
#if defined(DTOF_ISA_UNITS)
namespace dtof::kernels {
namespace isas {
using compiled_units = isa_list<DTOF_ISA_UNITS>;
}
using isa_units = isas::compiled_units;
} // namespace dtof::kernels
#endif
