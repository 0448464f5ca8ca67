// Included by the per-instruction-set translation units with
// DTOF_KERNELS_ARCH (an xsimd architecture tag) and DTOF_KERNELS_TABLE (the
// function's name) defined. Nothing else lives here: every symbol this file
// emits is a template instantiated on that architecture.

// GCC 12's own AVX-512 intrinsics headers trip -Wuninitialized once inlined
// (_mm512_undefined_* used on purpose; GCC bug 105593): not our code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "tables.hpp"

namespace dtof::kernels::detail {
const isa_table& DTOF_KERNELS_TABLE() {
    static_assert(DTOF_KERNELS_ARCH::supported(),
                  "this translation unit must be compiled with the instruction set's -m flags");
    static constexpr isa_table table = make_isa_table<DTOF_KERNELS_ARCH>();
    return table;
}
} // namespace dtof::kernels::detail
