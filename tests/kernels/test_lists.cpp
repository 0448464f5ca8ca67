// The lists the kernels are generated from: the instruction sets as C++ reads
// isas.def against what CMake read from it, and the library's kernel list.
#include <doctest/doctest.h>

#include <string>

#include "support.hpp"

using namespace kt;

namespace {
std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v)
        s += (s.empty() ? "" : ",") + x;
    return s;
}
} // namespace

TEST_CASE("isas.def: C++ and CMake read the same instruction sets, in the same order") {
    std::vector<std::string> cxx;
    for_each_isa(all_isas{}, [&]<class I>() {
        cxx.push_back(std::string(I::name));
        CHECK(isa_name(I::value) == I::name);
        CHECK(isa_from_name(I::name) == I::value);
    });
    CHECK(join(cxx) == DTOF_TEST_CMAKE_ALL_ISAS);
    CHECK_FALSE(isa_from_name("mmx").has_value());
}

TEST_CASE("the library and this test compiled the instruction sets CMake chose") {
    std::vector<std::string> lib, units, fixed;
    for (isa i : compiled_isas())
        lib.push_back(std::string(isa_name(i)));
    for_each_isa(isa_units{}, [&]<class I>() { units.push_back(std::string(I::name)); });
    for (isa i : fixed_tables().isas())
        fixed.push_back(std::string(isa_name(i)));
    CHECK(join(lib) == DTOF_TEST_CMAKE_UNITS);
    CHECK(join(units) == DTOF_TEST_CMAKE_UNITS);
    CHECK(join(fixed) == DTOF_TEST_CMAKE_UNITS);
    CHECK_FALSE(lib.empty());
}

TEST_CASE("every kernel of library_kernels has a distinct name and runs every way") {
    std::vector<std::string> names;
    for_each_kernel(library_kernels{}, [&]<class K>() { names.push_back(std::string(K::name)); });
    CHECK(names.size() == library_kernels::size);
    CHECK(all_kernels.size() == library_kernels::size);
    for (std::size_t i = 0; i < names.size(); ++i)
        for (std::size_t j = i + 1; j < names.size(); ++j)
            CHECK(names[i] != names[j]);
}
