#pragma once
// One table of row functions per instruction set; each is defined in a
// translation unit compiled with that set's flags.
#include <dtof/kernels/detail/entry.hpp>

namespace dtof::kernels::detail {
const isa_table& table_sse2();
const isa_table& table_sse4_2();
const isa_table& table_avx2();
const isa_table& table_avx512bw();
const isa_table& table_native();
} // namespace dtof::kernels::detail
