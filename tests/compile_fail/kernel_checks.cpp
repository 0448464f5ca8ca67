// Compile-time checks of the kernel extension points: DTOF_CF_CASE = n fails
// with case n's static_assert, -n is its twin that compiles.
#if DTOF_CF_CASE == 6 || DTOF_CF_CASE == -6
#if DTOF_CF_CASE == -6
#define DTOF_ISA_NAME sse2
#endif
#include <dtof/kernels/isa_unit.hpp>
int main() {}
#else

#if DTOF_CF_CASE == 5 || DTOF_CF_CASE == -5
// The widest instruction set, without its flags (twin: the baseline one).
#if DTOF_CF_CASE == 5
#define DTOF_ISA_NAME avx512bw
#else
#define DTOF_ISA_NAME sse2
#endif
#include <dtof/kernels/isa_unit.hpp>
#endif

#include <cstdint>

#include <dtof/kernels/dispatcher.hpp>
#include <dtof/kernels/library_kernels.hpp>
#include <dtof/kernels/pixel_kernels.hpp>

using namespace dtof;
using namespace dtof::kernels;

#if DTOF_CF_CASE == 4 || DTOF_CF_CASE == -4
// A descriptor whose op's counts disagree with its names (twin: they agree).
struct bad_kernel : phase_depth_kernel {
    static constexpr std::array<const char*, DTOF_CF_CASE == 4 ? 2 : 3> output_names{"a", "b"
#if DTOF_CF_CASE == -4
                                                                                 ,
                                                                                 "c"
#endif
    };
};
#endif

#if DTOF_CF_CASE == 5 || DTOF_CF_CASE == -5
DTOF_KERNELS_ISA_TABLE(dtof::kernels::library_kernels);
#endif

int main() {
    constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();
    [[maybe_unused]] const auto pc = plan_constants::of(plan);
    [[maybe_unused]] std::uint16_t u[4] = {};
    [[maybe_unused]] double d[4] = {};
    [[maybe_unused]] float f[4] = {};
    [[maybe_unused]] const velocity_maps vm{};
    [[maybe_unused]] const phase_maps pm{};
#if DTOF_CF_CASE == 1
    ratio_velocity<plan>(ratio_planes<double>{{d, 2, 2}, {d, 2, 2}}, vm);
#elif DTOF_CF_CASE == -1
    ratio_velocity<plan>(ratio_planes<std::uint16_t>{{u, 2, 2}, {u, 2, 2}}, vm);
#elif DTOF_CF_CASE == 2
    kernels::run<ratio_velocity_kernel, plan>(xsimd::default_arch{},
                                              homodyne_planes<float>{{f, 2, 2}, {f, 2, 2}}, vm);
#elif DTOF_CF_CASE == -2
    kernels::run<ratio_velocity_kernel, plan>(xsimd::default_arch{},
                                              ratio_planes<float>{{f, 2, 2}, {f, 2, 2}}, vm);
#elif DTOF_CF_CASE == 3
    constexpr auto t = make_kernel_table<kernel_list<ratio_velocity_kernel>, xsimd::default_arch>();
    (void)t.of<phase_depth_kernel>();
#elif DTOF_CF_CASE == -3
    constexpr auto t = make_kernel_table<kernel_list<ratio_velocity_kernel>, xsimd::default_arch>();
    (void)t.of<ratio_velocity_kernel>();
#elif DTOF_CF_CASE == 4 || DTOF_CF_CASE == -4
    (void)make_row_functions<bad_kernel, xsimd::default_arch>();
#endif
}
#endif
