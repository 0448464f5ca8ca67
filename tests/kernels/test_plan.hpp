#pragma once
// The plan of the kernel tests, also folded into the per-instruction-set tables.
#include <dtof/core/plan.hpp>

namespace kt {
inline constexpr dtof::frequency_plan test_plan = dtof::design<dtof::mhz(30), dtof::ms(1.5)>();
}
