// Which folded-plan tables this test binary holds (baseline code).
#include "support.hpp"

namespace kt_fixed {
#define DTOF_DECLARE(n) const dtof::kernels::detail::isa_table& fixed_table_##n();
DTOF_DECLARE(sse2)
DTOF_DECLARE(sse4_2)
DTOF_DECLARE(avx2)
DTOF_DECLARE(avx512bw)
#undef DTOF_DECLARE
} // namespace kt_fixed

namespace kt {
static_assert(test_plan == dtof::design<dtof::mhz(30), dtof::ms(1.5)>());
const kd::isa_table* fixed_table(isa which) {
    switch (which) {
#if DTOF_TEST_HAVE_SSE2
    case isa::sse2:
        return &kt_fixed::fixed_table_sse2();
#endif
#if DTOF_TEST_HAVE_SSE4_2
    case isa::sse4_2:
        return &kt_fixed::fixed_table_sse4_2();
#endif
#if DTOF_TEST_HAVE_AVX2
    case isa::avx2:
        return &kt_fixed::fixed_table_avx2();
#endif
#if DTOF_TEST_HAVE_AVX512BW
    case isa::avx512bw:
        return &kt_fixed::fixed_table_avx512bw();
#endif
    default:
        return nullptr;
    }
}
} // namespace kt
