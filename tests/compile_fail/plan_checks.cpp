// Each DTOF_CF_CASE N > 0 must fail to compile with its own message; the twin
// -N differs in one argument and must compile.
#include <dtof/core/plan.hpp>

using namespace dtof;

#if DTOF_CF_CASE == 1
constexpr auto plan = design<mhz(30), ms(1.5), 0>(); // k == l
#elif DTOF_CF_CASE == -1
constexpr auto plan = design<mhz(30), ms(1.5), 1>();
#elif DTOF_CF_CASE == 2
constexpr auto plan = design<mhz(30), ms(1.5), 17>(); // offset beyond the ratio model
#elif DTOF_CF_CASE == -2
constexpr auto plan = design<mhz(30), ms(1.5), 16>();
#elif DTOF_CF_CASE == 3
constexpr auto plan = design<hz(30.0003e6), ms(1.5), 1, ppm(1)>(); // snaps by 10 ppm
#elif DTOF_CF_CASE == -3
constexpr auto plan = design<hz(30.0003e6), ms(1.5), 1, ppm(20)>();
#elif DTOF_CF_CASE == 4
constexpr auto plan = design<mhz(30), ms(0)>();
#elif DTOF_CF_CASE == -4
constexpr auto plan = design<mhz(30), ms(0.5)>();
#elif DTOF_CF_CASE == 5
constexpr auto plan = design<hz(400), ms(1)>(); // 0.4 periods per exposure
#elif DTOF_CF_CASE == -5
constexpr auto plan = design<hz(1000), ms(1)>();
#elif DTOF_CF_CASE == 6
constexpr auto plan = exact_plan<hz(30e6 + 100), hz(30e6 + 100 + 1 / 1.5e-3), ms(1.5)>(); // k not an integer
#elif DTOF_CF_CASE == -6
constexpr auto plan = exact_plan<hz(30e6), hz(30e6 + 1 / 1.5e-3), ms(1.5)>();
#elif DTOF_CF_CASE == 7
constexpr auto plan = exact_plan<hz(30e6), hz(30e6 + 500), ms(1.5)>(); // l not an integer
#elif DTOF_CF_CASE == -7
constexpr auto plan = exact_plan<hz(30e6), hz(30e6 + 2000), ms(1.5)>();
#elif DTOF_CF_CASE == 8
constexpr auto plan = exact_plan<hz(30e6), hz(30e6), ms(1.5)>(); // homodyne twice
#elif DTOF_CF_CASE == -8
constexpr auto plan = exact_plan<hz(30e6), hz(30e6 - 1 / 1.5e-3), ms(1.5)>();
#else
#error "define DTOF_CF_CASE"
#endif

int main() { return static_cast<int>(plan.k % 2); }
