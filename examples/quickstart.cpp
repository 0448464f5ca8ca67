// Design a plan at compile time, simulate one moving pixel with the exact
// forward model, and estimate its velocity, depth and amplitude.
#include <cstdio>
#include <dtof/dtof.hpp>

int main() {
    using namespace dtof;
    constexpr frequency_plan plan = design<mhz(30), ms(1.5)>(); // k = 45000, l = 45001
    std::printf("plan: k = %lld, l = %lld, f_g = %.3f Hz, f_h = %.3f Hz\n",
                static_cast<long long>(plan.k), static_cast<long long>(plan.l),
                plan.illumination_hz(), plan.heterodyne_hz());
    std::printf("      ratio %.4g per m/s, range %.3f m, linear formula 1 %% off at %.1f m/s\n",
                plan.ratio_per_mps(), plan.unambiguous_range_m(), plan.linear_error_speed_mps());

    // One pixel 1.8 m away moving towards the camera at 12 m/s, 1e5 electrons at best phase.
    const auto model = sinusoidal_model(plan, 1e5 / (0.5 * plan.exposure_s()));
    const auto light = received_light::colocated(1.0, 0.2, 1.8, 12.0);
    const double h0 = model.difference(model.window(plan.heterodyne_hz(), 0.0, 0.0), light);
    const double h90 = model.difference(model.window(plan.heterodyne_hz(), pi / 2, 0.0), light);
    const double m0 = model.difference(model.window(plan.illumination_hz(), 0.0, 0.0), light);
    const double m90 = model.difference(model.window(plan.illumination_hz(), pi / 2, 0.0), light);
    std::printf("pixel: h0 = %.2f, m0 = %.2f, m90 = %.2f electrons\n", h0, m0, m90);

    const double v = velocity_of_ratio(plan, heterodyne_ratio(h0, m0));
    const double vq = quadrature_velocity(plan, h0, h90, m0, m90);
    const auto ph = homodyne_phase(m0, m90);
    const double depth =
        corrected_depth(plan, ph.phase_rad, plan.doppler_shift(v), 0.5 * plan.exposure_s(), 0.0);
    std::printf("estimate: v = %.6f m/s (ratio), %.6f m/s (quadrature), linear formula %.4f m/s\n",
                v, vq, linear_velocity_of_ratio(plan, heterodyne_ratio(h0, m0)));
    std::printf("          depth %.6f m, amplitude %.6f\n", depth,
                amplitude_of_magnitude(plan, ph.magnitude, plan.doppler_shift(v)) /
                    model.electrons_per_unit);
    std::printf("precision with 1e5 electrons per bucket: %.1f m/s per pixel\n",
                plan.velocity_sigma_mps(1e5));
    return 0;
}
