#include <cstdio>
#include <dtof/dtof.hpp>

int main() {
    constexpr auto plan = dtof::design<dtof::mhz(30), dtof::ms(1.5)>();
    static_assert(plan.k == 45000);
    const auto model = dtof::sinusoidal_model(plan);
    const auto light = dtof::received_light::colocated(1.0, 0.0, 2.0, 10.0);
    const double h = model.difference(model.window(plan.heterodyne_hz(), 0.0, 0.0), light);
    const double m = model.difference(model.window(plan.illumination_hz(), 0.0, 0.0), light);
    const double v = dtof::velocity_of_ratio(plan, h / m);
    std::printf("consumer velocity %.6f m/s\n", v);
    return (v > 9.999 && v < 10.001) ? 0 : 1;
}
