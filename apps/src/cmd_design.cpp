// dtof design: the orthogonal frequency plan for a frequency and an exposure,
// and what it means for velocity measurement.
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dtof/core/plan.hpp"

namespace dtof::tool {

int run_design(const design_args& a, std::ostream& out) {
    if (!(a.electrons > 0) || !std::isfinite(a.electrons))
        throw usage_error("--electrons must be a positive number of electrons per bucket, got " +
                          std::to_string(a.electrons));
    if (!(a.contrast > 0) || a.contrast > 1)
        throw usage_error("--contrast must be in (0, 1], got " + std::to_string(a.contrast));
    const plan_outcome o = evaluate_design(a.frequency_hz, a.exposure_s, a.offset);
    if (o.status != plan_status::ok)
        throw usage_error("no plan for " + std::to_string(a.frequency_hz) + " Hz and " +
                          std::to_string(a.exposure_s) + " s (offset " + std::to_string(a.offset) +
                          "): " + describe(o.status));
    const frequency_plan& p = o.plan;
    const double dw_per_mps = p.doppler_shift_per_mps();
    const double sigma_v = p.velocity_sigma_mps(a.electrons, a.contrast);
    const double linear_1pct = p.linear_error_speed_mps(0.01);
    if (a.json) {
        nlohmann::json j;
        j["k"] = p.k;
        j["l"] = p.l;
        j["offset"] = p.offset();
        j["exposure_s"] = p.exposure_s();
        j["illumination_hz"] = p.illumination_hz();
        j["heterodyne_hz"] = p.heterodyne_hz();
        j["requested_hz"] = a.frequency_hz;
        j["snap_relative"] = o.snap_relative;
        j["beat_rad_s"] = p.beat_rad_s();
        j["doppler_shift_rad_s_per_mps"] = dw_per_mps;
        j["ratio_per_mps"] = p.ratio_per_mps();
        j["unambiguous_range_m"] = p.unambiguous_range_m();
        j["linear_error_1pct_mps"] = linear_1pct;
        j["electrons"] = a.electrons;
        j["contrast"] = a.contrast;
        j["velocity_sigma_mps"] = sigma_v;
        out << j.dump(2) << '\n';
        return 0;
    }
    char buf[512];
    auto line = [&](const char* fmt, auto... args) {
        std::snprintf(buf, sizeof buf, fmt, args...);
        out << buf << '\n';
    };
    line("plan: k = %lld illumination periods, l = %lld heterodyne periods per exposure T = %.9g s",
         static_cast<long long>(p.k), static_cast<long long>(p.l), p.exposure_s());
    line("illumination f_g = %.17g Hz (requested %.17g Hz, snapped by %.3g ppm)",
         p.illumination_hz(), a.frequency_hz, o.snap_relative * 1e6);
    line("heterodyne   f_h = %.17g Hz (f_h - f_g = %.9g Hz)", p.heterodyne_hz(),
         p.heterodyne_hz() - p.illumination_hz());
    line("Doppler shift: %.6g rad/s (%.6g Hz) per m/s of radial velocity", dw_per_mps,
         dw_per_mps / (2.0 * 3.14159265358979323846));
    line("ratio h/m: %.6g per m/s (exact: r = -dw / (D - dw), D = %.6g rad/s)", p.ratio_per_mps(),
         p.beat_rad_s());
    line("unambiguous range: %.6g m", p.unambiguous_range_m());
    line("the linear formula dw = -r D errs by 1 %% from %.6g m/s", linear_1pct);
    line("velocity precision per pixel with %.6g electrons per bucket (contrast %.3g): %.4g m/s",
         a.electrons, a.contrast, sigma_v);
    return 0;
}

} // namespace dtof::tool
