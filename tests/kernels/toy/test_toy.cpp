// A kernel defined outside the library (toy_kernel.hpp), built per instruction
// set by dtof_add_isa_sources and dispatched at run time through the public
// extension points only, against its own scalar reference.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <dtof/core/error.hpp>
#include <dtof/kernels/dispatcher.hpp>
#include <dtof/kernels/reference_pixels.hpp>

#include "toy_kernel.hpp"

namespace {

using namespace dtof;
using namespace dtof::kernels;

const dispatcher<toy::toy_kernels>& toy_dispatcher() {
    static const auto d = dispatcher<toy::toy_kernels>::of<isa_units>();
    return d;
}

constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();

} // namespace

TEST_CASE("a kernel of one's own runs on every compiled instruction set like its reference") {
    const int w = 37, h = 5; // a tail on every instruction set
    std::vector<float> a(std::size_t(w) * h), b(a.size());
    std::mt19937 g(7);
    std::uniform_real_distribution<float> u(-2.0f, 10.0f);
    for (std::size_t i = 0; i < a.size(); ++i) {
        a[i] = u(g);
        b[i] = u(g);
    }
    a[3] = std::nanf("");
    const toy::pair_planes<float> in{{a.data(), w, h}, {b.data(), w, h}};
    pixel_options opt;
    opt.gain_e_per_dn = 2.0f;
    opt.min_magnitude_e = 1.0f;

    std::vector<float> rd(a.size()), rs(a.size());
    std::vector<std::uint8_t> rr(a.size());
    reference::run<toy::pair_kernel>(plan, in,
                                     toy::pair_maps{{rd.data(), w, h}, {rs.data(), w, h},
                                                    {rr.data(), w, h}},
                                     opt);
    CHECK(rr[3] == reason::not_finite);

    const auto& d = toy_dispatcher();
    CHECK(d.isas() == std::vector<isa>(compiled_isas()));
    REQUIRE_FALSE(d.available().empty());
    for (isa set : d.available()) {
        INFO(std::string(isa_name(set)));
        std::vector<float> kd(a.size(), -1.0f), ks(a.size(), -1.0f);
        std::vector<std::uint8_t> kr(a.size(), 0xEE);
        d.run<toy::pair_kernel>(plan_constants::of(plan), in,
                                toy::pair_maps{{kd.data(), w, h}, {ks.data(), w, h},
                                               {kr.data(), w, h}},
                                opt, set);
        int valid = 0;
        for (std::size_t i = 0; i < a.size(); ++i) {
            REQUIRE(kr[i] == rr[i]);
            if (rr[i] != reason::none) {
                CHECK(std::isnan(kd[i]));
                CHECK(std::isnan(ks[i]));
                continue;
            }
            ++valid;
            CHECK(kd[i] == doctest::Approx(rd[i]).epsilon(1e-6));
            CHECK(ks[i] == doctest::Approx(rs[i]).epsilon(1e-6));
        }
        CHECK(valid > w * h / 2);
    }
}

TEST_CASE("a kernel of one's own gets the library's checks and instruction-set errors") {
    std::vector<float> a(12), b(10), o(12);
    const toy::pair_planes<float> in{{a.data(), 4, 3}, {b.data(), 5, 2}};
    const toy::pair_maps out{{o.data(), 4, 3}, {}, {}};
    const auto pc = plan_constants::of(plan);
    try {
        toy_dispatcher().run<toy::pair_kernel>(pc, in, out);
        FAIL("no error");
    } catch (const domain_error& e) {
        CHECK(std::string(e.what()).find("dtof::kernels::toy_pair: input plane b is 5 x 2") !=
              std::string::npos);
    }
    // An instruction set the target did not compile
    std::optional<isa> missing;
    for_each_isa(all_isas{}, [&]<class I>() {
        bool compiled = false;
        for (isa i : toy_dispatcher().isas())
            compiled = compiled || i == I::value;
        if (!compiled) missing = I::value;
    });
    if (missing) {
        const toy::pair_planes<float> ok{{a.data(), 4, 3}, {a.data(), 4, 3}};
        CHECK_THROWS_AS(toy_dispatcher().run<toy::pair_kernel>(pc, ok, out, {}, *missing),
                        domain_error);
    }
}
