#pragma once
// Run-time choice of instruction set for a list of kernels: a dispatcher holds
// one kernel_table per instruction set a target compiled (one translation
// unit per set, see isa_unit.hpp and CMake's dtof_add_isa_sources), checks a
// call in baseline code and runs it through the table of the best set this
// CPU supports, or of the one asked for. The library's own kernels go through
// one (dispatch.hpp); code of your own builds another the same way:
//
//   // my_kernels_isa.cpp, compiled once per instruction set:
//   #include <dtof/kernels/isa_unit.hpp>
//   #include "my_kernels.hpp"
//   DTOF_KERNELS_ISA_TABLE(my_list);
//
//   // baseline code (CMake: dtof_add_isa_sources(app my_kernels_isa.cpp)):
//   static const auto d = dtof::kernels::dispatcher<my_list>::of<dtof::kernels::isa_units>();
//   d.run<my_kernel>(plan_constants, planes, maps, options);
//
// Linking dtof::kernels_dispatch provides the CPU checks.
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "isa.hpp"
#include "kernel.hpp"
#include "maps.hpp"
#include "plan_constants.hpp"

namespace dtof::kernels {

namespace detail {
/// Throws dtof::domain_error: `chosen` is not compiled in (of `compiled`) or not supported here.
[[noreturn]] void throw_isa_unavailable(isa chosen, const std::vector<isa>& compiled);
} // namespace detail

template <class List>
class dispatcher {
public:
    struct unit {
        isa set;
        const kernel_table<List>* table;
    };

    dispatcher() = default;
    /// Units lowest instruction set first.
    explicit dispatcher(std::vector<unit> units) : units_(std::move(units)) {}

    /// The tables isa_table<List, I, C>() of every descriptor I of Units (e.g. isa_units).
    template <class Units, class C = runtime_plan>
    static dispatcher of() {
        std::vector<unit> v;
        for_each_isa(Units{}, [&]<class I>() { v.push_back({I::value, &isa_table<List, I, C>()}); });
        return dispatcher(std::move(v));
    }

    /// Instruction sets of the units, lowest first.
    std::vector<isa> isas() const {
        std::vector<isa> v;
        for (const auto& u : units_)
            v.push_back(u.set);
        return v;
    }
    /// The units this CPU supports, lowest first.
    std::vector<isa> available() const {
        std::vector<isa> v;
        for (const auto& u : units_)
            if (cpu_supports(u.set)) v.push_back(u.set);
        return v;
    }

    /// The table of `which` (nullopt: the best one this CPU supports); dtof::domain_error
    /// naming the available ones if it is not compiled in or not supported here.
    const kernel_table<List>& table(std::optional<isa> which = std::nullopt) const {
        if (!which) {
            for (auto u = units_.rbegin(); u != units_.rend(); ++u)
                if (cpu_supports(u->set)) return *u->table;
            detail::throw_isa_unavailable(best_isa(), isas());
        }
        for (const auto& u : units_)
            if (u.set == *which && cpu_supports(u.set)) return *u.table;
        detail::throw_isa_unavailable(*which, isas());
    }

    /// Kernel K through the table of `which` (nullopt: the best), plan at run time.
    template <class K, class Planes>
    void run(const plan_constants& plan, const Planes& in, const typename K::maps& out,
             const pixel_options& opt = {}, std::optional<isa> which = std::nullopt,
             const kernel_arguments<K>& args = {}) const {
        const kernel_table<List>& t = table(which);
        const row_functions& f = t.template of<K>();
        check_plan<K>(plan);
        run_row_job<sample_of_t<Planes>>(f, plan, make_row_job<K>(in, out, opt, t.alignment, args),
                                         opt);
    }

private:
    std::vector<unit> units_;
};

} // namespace dtof::kernels
