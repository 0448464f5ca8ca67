#pragma once
// The extension points of the pixel kernels. A kernel is described once, by a
// descriptor type (see library_kernels.hpp for the library's own):
//
//   struct my_kernel {
//       static constexpr std::string_view name = "my_kernel";    // benchmarks, tests
//       static constexpr const char* function = "my_kernel";     // error messages (optional)
//       template <class Sample> using planes = my_planes<Sample>;  // input views
//       using maps = my_maps;                                      // float maps + `reason`
//       using arguments = kernels::no_arguments;                   // or time_shift (optional)
//       static constexpr std::array<const char*, NI> input_names{...};
//       static constexpr std::array<const char*, NO> output_names{...};
//       template <class Sample>
//       static constexpr std::array<image_view<const Sample>, NI> inputs(const planes<Sample>&);
//       static constexpr std::array<image_view<float>, NO> outputs(const maps&);
//       template <class C>                    // C: runtime_plan or folded_plan<plan>
//       static constexpr my_op<C> make_op(const C& constants, const row_job& job);
//       template <class Sample>               // the scalar double-precision reference
//       static reference::pixel_result reference(const frequency_plan&,
//           const std::array<Sample, NI>&, bool masked, const pixel_options&, const arguments&);
//       static constexpr std::array<double reference::pixel_result::*, NO> reference_outputs{...};
//   };
//
// The op (ops.hpp shows the library's) has `inputs` and `outputs` counts and
// `template <class A> void operator()(const batch<float, A> (&in)[NI],
// batch<float, A> (&out)[NO], op_codes<A>&) const`.
//
// A kernel_list<K...> of descriptors becomes, for one xsimd architecture, a
// kernel_table of row functions (make_kernel_table, built in a translation
// unit compiled for that architecture: isa_unit.hpp and CMake's
// dtof_add_isa_sources). Baseline code checks a call into a row_job
// (make_row_job) and runs it through the table's pointers (run_row_job).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

#include "../core/view.hpp"
#include "detail/prepare.hpp"
#include "detail/row_loop.hpp"
#include "maps.hpp"
#include "plan_constants.hpp"
#include "row_pool.hpp"

namespace dtof::kernels {

using detail::op_codes;
using detail::row_job;

/// The constants a table's row functions compute with: plans at run time ...
using runtime_plan = detail::runtime_constants;
/// ... or one plan folded in at compile time.
template <frequency_plan Plan>
using folded_plan = detail::fixed_constants<Plan>;

/// Extra arguments of a kernel call: none ...
struct no_arguments {};
/// ... or t_mid - t_ref [s], the time a phase is moved by (the corrected depth).
struct time_shift {
    double mid_minus_ref_s = 0.0;
};

/// A list of kernel descriptors.
template <class... K>
struct kernel_list {
    static constexpr std::size_t size = sizeof...(K);
};

namespace detail {

template <class K>
struct arguments_of {
    using type = no_arguments;
};
template <class K>
    requires requires { typename K::arguments; }
struct arguments_of<K> {
    using type = typename K::arguments;
};

template <class K>
constexpr const char* function_of() {
    if constexpr (requires { K::function; })
        return K::function;
    else
        return K::name.data();
}

template <class K, class List>
struct index_in;
template <class K, class... Ks>
struct index_in<K, kernel_list<Ks...>> {
    static constexpr std::size_t count = (std::size_t(std::is_same_v<K, Ks>) + ... + 0);
    static constexpr std::size_t value = [] {
        constexpr bool same[] = {std::is_same_v<K, Ks>..., false};
        std::size_t i = 0;
        while (i < sizeof...(Ks) && !same[i])
            ++i;
        return i;
    }();
};

} // namespace detail

/// The sample type of a planes struct (planes<Sample>).
template <class Planes>
struct sample_of;
template <template <class> class P, class S>
struct sample_of<P<S>> {
    using type = S;
};
template <class Planes>
using sample_of_t = typename sample_of<Planes>::type;

/// Whether Planes are kernel K's input planes of some sample type.
template <class K, class Planes>
concept planes_of =
    requires { typename sample_of<Planes>::type; } &&
    std::is_same_v<Planes, typename K::template planes<typename sample_of<Planes>::type>>;

/// The extra arguments of kernel K (no_arguments unless it names some).
template <class K>
using kernel_arguments = typename detail::arguments_of<K>::type;

/// The number of input planes and output maps of kernel K.
template <class K>
inline constexpr int kernel_inputs = static_cast<int>(K::input_names.size());
template <class K>
inline constexpr int kernel_outputs = static_cast<int>(K::output_names.size());

/// Whether K is in the list, and where.
template <class K, class List>
inline constexpr bool in_kernel_list = detail::index_in<K, List>::count == 1;
template <class K, class List>
inline constexpr std::size_t kernel_index = detail::index_in<K, List>::value;

/// Calls f.template operator()<K>() for every descriptor K of the list, in order.
template <class... K, class F>
constexpr void for_each_kernel(kernel_list<K...>, F&& f) {
    (f.template operator()<K>(), ...);
}

/// The checks every descriptor must pass, one readable message each.
template <class K>
constexpr bool check_descriptor() {
    static_assert(requires { std::string_view(K::name); },
                  "dtof::kernels: a kernel descriptor needs `static constexpr std::string_view "
                  "name`");
    static_assert(requires { typename K::maps; } && requires { typename K::template planes<float>; },
                  "dtof::kernels: a kernel descriptor needs `using maps` and `template <class "
                  "Sample> using planes`");
    static_assert(kernel_inputs<K> >= 1 && kernel_inputs<K> <= detail::max_planes &&
                      kernel_outputs<K> >= 1 && kernel_outputs<K> <= detail::max_planes,
                  "dtof::kernels: a kernel reads 1 to 4 input planes and writes 1 to 4 float maps");
    using op = decltype(K::make_op(runtime_plan{}, row_job{}));
    static_assert(op::inputs == kernel_inputs<K> && op::outputs == kernel_outputs<K>,
                  "dtof::kernels: the op's inputs and outputs counts must match the descriptor's "
                  "input_names and output_names");
    static_assert(K::reference_outputs.size() == K::output_names.size(),
                  "dtof::kernels: reference_outputs names one pixel_result field per output map");
    return true;
}

namespace detail {

template <class Sample>
constexpr void check_sample() {
    static_assert(
        std::is_same_v<Sample, float> || std::is_same_v<Sample, std::uint16_t>,
        "dtof::kernels: input planes are float (electrons) or std::uint16_t (digital numbers)");
}

/// The constants a row function computes with: the run-time ones it is given,
/// or a plan's folded ones (C = fixed_constants<plan>), which ignore them.
template <class C>
constexpr C constants_of(const runtime_constants& rc) {
    if constexpr (std::is_same_v<C, runtime_constants>)
        return rc;
    else
        return C{};
}

} // namespace detail

/// One row function signature for every kernel, sample type and alignment.
using row_fn = void (*)(const row_job&, const runtime_plan&, int y0, int y1);

/// Rows [y0, y1) of kernel K on architecture A with constants C.
template <class K, class A, class C, class Sample, bool Aligned>
void kernel_rows(const row_job& job, const runtime_plan& rc, int y0, int y1) {
    detail::run_rows<A, Sample, Aligned>(K::make_op(detail::constants_of<C>(rc), job), job, y0,
                                         y1);
}

/// The row functions of one kernel: [sample: 0 float, 1 uint16][aligned: 0, 1].
struct row_functions {
    row_fn fn[2][2];
};

/// The row functions of every kernel of a list, for one architecture.
template <class List>
struct kernel_table;
template <class... K>
struct kernel_table<kernel_list<K...>> {
    using list = kernel_list<K...>;
    row_functions rows[sizeof...(K) > 0 ? sizeof...(K) : 1];
    unsigned alignment; ///< bytes, for aligned loads and stores

    template <class Kernel>
    constexpr const row_functions& of() const {
        static_assert(in_kernel_list<Kernel, list>,
                      "dtof::kernels: this kernel is not (or more than once) in the table's "
                      "kernel_list");
        return rows[kernel_index<Kernel, list>];
    }
};

/// The row functions of kernel K for architecture A.
template <class K, class A, class C = runtime_plan>
constexpr row_functions make_row_functions() {
    static_assert(check_descriptor<K>());
    return {{{&kernel_rows<K, A, C, float, false>, &kernel_rows<K, A, C, float, true>},
             {&kernel_rows<K, A, C, std::uint16_t, false>,
              &kernel_rows<K, A, C, std::uint16_t, true>}}};
}

/// Every kernel of List for architecture A; C = runtime_plan (plans at run time)
/// or folded_plan<plan> (one plan folded in). Build it in code compiled for A.
template <class List, class A, class C = runtime_plan>
constexpr kernel_table<List> make_kernel_table() {
    kernel_table<List> t{};
    std::size_t i = 0;
    for_each_kernel(List{}, [&]<class K>() { t.rows[i++] = make_row_functions<K, A, C>(); });
    t.alignment = static_cast<unsigned>(A::alignment());
    return t;
}

/// The table of List for instruction set Isa (an isas:: descriptor), defined
/// only in a translation unit compiled for Isa (isa_unit.hpp,
/// DTOF_KERNELS_ISA_TABLE); declared here for the baseline code that calls it.
template <class List, class Isa, class C = runtime_plan>
const kernel_table<List>& isa_table();

/// A call of kernel K checked completely and flattened into a row job (dtof::domain_error
/// naming the view otherwise). `alignment`: the table's, checked where opt.require_aligned.
template <class K, class Planes>
row_job make_row_job(const Planes& in, const typename K::maps& out, const pixel_options& opt,
                     std::size_t alignment, const kernel_arguments<K>& args = {}) {
    static_assert(planes_of<K, Planes>, "dtof::kernels: these are not the input planes of this "
                                        "kernel (its descriptor's planes<Sample>)");
    detail::check_sample<sample_of_t<Planes>>();
    static_assert(check_descriptor<K>());
    const auto views = K::inputs(in);
    const auto maps = K::outputs(out);
    std::array<detail::named_input, kernel_inputs<K>> named_in;
    std::array<detail::named_output, kernel_outputs<K>> named_out;
    for (std::size_t i = 0; i < named_in.size(); ++i)
        named_in[i] = detail::input(views[i], K::input_names[i]);
    for (std::size_t o = 0; o < named_out.size(); ++o)
        named_out[o] = {maps[o], K::output_names[o]};
    double shift = 0.0;
    if constexpr (std::is_same_v<kernel_arguments<K>, time_shift>) shift = args.mid_minus_ref_s;
    return detail::prepare(detail::function_of<K>(), named_in.data(),
                           named_in.data() + named_in.size(), named_out.data(),
                           named_out.data() + named_out.size(), out.reason, opt, shift, alignment);
}

/// The plan checks of every kernel call (dtof::domain_error).
template <class K>
void check_plan(const plan_constants& plan) {
    detail::check_plan(detail::function_of<K>(), plan);
}

/// Runs a checked job through one kernel's row functions, on the calling thread
/// or opt.pool. Baseline code: it only calls through the pointers.
template <class Sample>
void run_row_job(const row_functions& f, const plan_constants& plan, const row_job& job,
                 const pixel_options& opt) {
    detail::check_sample<Sample>();
    if (job.width <= 0 || job.height <= 0) return;
    const row_fn fn =
        f.fn[std::is_same_v<Sample, std::uint16_t> ? 1 : 0][opt.require_aligned ? 1 : 0];
    const runtime_plan c = detail::make_runtime_constants(plan);
    if (opt.pool)
        opt.pool->run(job.height, [&](int y0, int y1) { fn(job, c, y0, y1); });
    else
        fn(job, c, 0, job.height);
}

} // namespace dtof::kernels
