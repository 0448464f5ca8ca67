// The folded-plan tables this test binary holds (baseline code).
#include "support.hpp"

namespace kt {
using folded = dtof::kernels::folded_plan<test_plan>;

const dispatcher<library_kernels>& fixed_tables() {
    static const auto d = dispatcher<library_kernels>::of<isa_units, folded>();
    return d;
}
} // namespace kt
