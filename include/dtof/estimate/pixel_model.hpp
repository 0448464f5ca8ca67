#pragma once
// One pixel's measurements as a function of its three unknowns
//     theta = (a, phi(t_ref), dw):
// amplitude, phase at the reference time, and Doppler shift [rad/s], with the
// motion linear in time across all subframes: L(t) = L(t_ref) + L' (t - t_ref),
// L(t_ref) = c phi / w_g, L' = -c dw / w_g (model.md, "Motion between subframes").
// Both the model fit and the Cramer-Rao bound use it.
#include <array>
#include <cstddef>
#include <vector>

#include "../model/forward.hpp"

namespace dtof {

struct pixel_parameters {
    double amplitude = 0.0;     ///< a
    double phase_ref_rad = 0.0; ///< phi(t_ref)
    double doppler_shift = 0.0; ///< dw [rad/s]
};

template <periodic_signal Sensor, periodic_signal Illumination>
class pixel_model {
  public:
    pixel_model(const measurement_model<Sensor, Illumination>& model,
                std::vector<exposure_window> subframes, double reference_time_s)
        : model_(model), subframes_(std::move(subframes)), t_ref_(reference_time_s) {}

    std::size_t size() const { return subframes_.size(); }
    const std::vector<exposure_window>& subframes() const { return subframes_; }
    const measurement_model<Sensor, Illumination>& model() const { return model_; }
    double reference_time_s() const { return t_ref_; }

    received_light light(const pixel_parameters& p) const {
        const double w_g = two_pi * model_.illumination_hz;
        return {p.amplitude, 0.0, p.phase_ref_rad * speed_of_light / w_g,
                -p.doppler_shift * speed_of_light / w_g, t_ref_};
    }
    /// Expected A - B of subframe j [electrons].
    double predict(std::size_t j, const pixel_parameters& p) const {
        return model_.difference(subframes_[j], light(p));
    }
    /// Jacobian row of subframe j: d(A - B)/d(a, phi, dw). The model is linear
    /// in a; the other two by central differences (truncation ~1e-12 relative).
    std::array<double, 3> gradient(std::size_t j, const pixel_parameters& p, double value) const {
        constexpr double h_phi = 1e-5;
        const double h_dw = 1e-3 * (1.0 + std::fabs(p.doppler_shift) * 1e-3);
        auto at = [&](double dphi, double ddw) {
            return predict(j, {p.amplitude, p.phase_ref_rad + dphi, p.doppler_shift + ddw});
        };
        const double da = p.amplitude != 0.0 ? value / p.amplitude
                                             : predict(j, {1.0, p.phase_ref_rad, p.doppler_shift});
        return {da, (at(h_phi, 0) - at(-h_phi, 0)) / (2 * h_phi),
                (at(0, h_dw) - at(0, -h_dw)) / (2 * h_dw)};
    }

  private:
    measurement_model<Sensor, Illumination> model_;
    std::vector<exposure_window> subframes_;
    double t_ref_;
};

} // namespace dtof
