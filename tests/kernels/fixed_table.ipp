// Included by fixed_<isa>.cpp with DTOF_TEST_ARCH and DTOF_TEST_TABLE defined:
// every kernel with test_plan folded in, for one instruction set.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <dtof/core/plan.hpp>
#include <dtof/kernels/detail/entry.hpp>

namespace kt_fixed {
inline constexpr dtof::frequency_plan plan = dtof::design<dtof::mhz(30), dtof::ms(1.5)>();
const dtof::kernels::detail::isa_table& DTOF_TEST_TABLE() {
    static constexpr auto table =
        dtof::kernels::detail::make_isa_table<DTOF_TEST_ARCH,
                                              dtof::kernels::detail::fixed_constants<plan>>();
    return table;
}
} // namespace kt_fixed
