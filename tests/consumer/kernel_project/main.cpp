#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <dtof/kernels/dispatcher.hpp>
#include <dtof/kernels/reference_pixels.hpp>

#include "toy_kernel.hpp"

int main() {
    using namespace dtof;
    using namespace dtof::kernels;
    constexpr frequency_plan plan = design<mhz(30), ms(1.5)>();
    static const auto d = dispatcher<toy::toy_kernels>::of<isa_units>();
    const int w = 21, h = 3;
    std::vector<float> a(w * h), b(w * h), rd(w * h), rs(w * h), kd(w * h), ks(w * h);
    std::vector<std::uint8_t> rr(w * h), kr(w * h);
    for (int i = 0; i < w * h; ++i) {
        a[std::size_t(i)] = 0.5f * float(i % 7);
        b[std::size_t(i)] = 0.25f * float(i % 5);
    }
    const toy::pair_planes<float> in{{a.data(), w, h}, {b.data(), w, h}};
    pixel_options opt;
    opt.min_magnitude_e = 0.5f;
    reference::run<toy::pair_kernel>(plan, in, {{rd.data(), w, h}, {rs.data(), w, h}, {rr.data(), w, h}}, opt);
    std::string sets;
    for (isa set : d.available()) {
        d.run<toy::pair_kernel>(plan_constants::of(plan), in,
                                {{kd.data(), w, h}, {ks.data(), w, h}, {kr.data(), w, h}}, opt, set);
        for (int i = 0; i < w * h; ++i) {
            const std::size_t k = std::size_t(i);
            const bool same = kr[k] == rr[k] && (rr[k] != 0 || (std::fabs(kd[k] - rd[k]) < 1e-6f &&
                                                                  std::fabs(ks[k] - rs[k]) < 1e-6f));
            if (!same) {
                std::printf("kernel consumer: %s differs at pixel %d\n", std::string(isa_name(set)).c_str(), i);
                return 1;
            }
        }
        sets += (sets.empty() ? "" : ",") + std::string(isa_name(set));
    }
    std::printf("kernel consumer: %s: ok\n", sets.c_str());
    return sets.empty() ? 1 : 0;
}
