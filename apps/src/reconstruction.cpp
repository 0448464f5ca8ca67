#include "reconstruction.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "dtof/align/error.hpp"
#include "dtof/core/correlation.hpp"
#include "dtof/core/error.hpp"
#include "dtof/estimate/fit.hpp"
#include "dtof/estimate/phase.hpp"
#include "dtof/estimate/quadrature.hpp"
#include "dtof/estimate/ratio.hpp"
#include "dtof/kernels/reason.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/model/forward.hpp"

#ifdef DTOF_TOOL_HAVE_KERNELS
#include "dtof/kernels/dispatch.hpp"
#endif

#ifndef DTOF_VERSION
#define DTOF_VERSION "unknown"
#endif

namespace dtof::tool {

std::string to_string(estimator_kind e) {
    switch (e) {
    case estimator_kind::automatic:
        return "auto";
    case estimator_kind::ratio:
        return "ratio";
    case estimator_kind::linear:
        return "linear";
    case estimator_kind::quadrature:
        return "quadrature";
    case estimator_kind::fit:
        return "fit";
    }
    return "?";
}

estimator_kind estimator_of(const std::string& name) {
    for (auto e : {estimator_kind::automatic, estimator_kind::ratio, estimator_kind::linear,
                   estimator_kind::quadrature, estimator_kind::fit})
        if (to_string(e) == name) return e;
    throw domain_error("unknown estimator \"" + name +
                       "\"; expected auto, ratio, linear, quadrature or fit");
}

const char* to_string(pixel_reason r) {
    switch (r) {
    case pixel_reason::ok:
        return "ok";
    case pixel_reason::no_data:
        return "no_data";
    case pixel_reason::saturated:
        return "saturated";
    case pixel_reason::low_signal:
        return "low_signal";
    case pixel_reason::ambiguous:
        return "ambiguous";
    case pixel_reason::not_converged:
        return "not_converged";
    case pixel_reason::out_of_range:
        return "out_of_range";
    }
    return "?";
}

namespace {

constexpr double relative_frequency_tolerance = 1e-9;
constexpr double phase_tolerance_rad = 1e-9;
/// Cycles by which (f_h - f_g) t_j may miss an integer and still count as
/// phase-synchronous (the ratio then errs by about 2 pi times this, relative).
constexpr double sync_tolerance_cycles = 1e-7;
/// A bucket this close to the full well (relative) counts as saturated.
constexpr double saturation_margin = 2e-3;

bool same_frequency(double a, double b) {
    return std::fabs(a - b) <= relative_frequency_tolerance * std::fabs(b);
}

/// 0 for psi ~ 0, 1 for psi ~ pi/2, -1 otherwise.
int quarter_of(double psi) {
    const double w = wrap_phase(psi);
    if (w < phase_tolerance_rad || two_pi - w < phase_tolerance_rad) return 0;
    if (std::fabs(w - pi / 2) < phase_tolerance_rad) return 1;
    return -1;
}

/// The signal's fundamental amplitude if it is a pure cosine of phase 0, else 0.
double pure_fundamental(const std::vector<harmonic>& hs) {
    double fundamental = 0.0;
    for (std::size_t n = 0; n < hs.size(); ++n) {
        if (hs[n].amplitude == 0.0) continue;
        if (n != 0 || std::fabs(std::remainder(hs[n].phase_rad, two_pi)) > phase_tolerance_rad)
            return 0.0;
        fundamental = hs[n].amplitude;
    }
    return fundamental;
}

harmonic_series series_of(const std::vector<harmonic>& hs) {
    return harmonic_series{hs, 0.0};
}

struct plane_image {
    std::vector<float> value;
    std::vector<std::uint8_t> valid;
};

plane_image demultiplexed(const any_layout& layout, const capture_meta& meta, const raw_planes& raw,
                          int subframe) {
    plane_image img;
    const std::size_t n =
        static_cast<std::size_t>(meta.width) * static_cast<std::size_t>(meta.height);
    img.value.assign(n, 0.0f);
    img.valid.assign(n, 0);
    layout.demultiplex(meta, raw, subframe,
                       image_view<float>(img.value.data(), meta.width, meta.height),
                       image_view<std::uint8_t>(img.valid.data(), meta.width, meta.height));
    return img;
}

/// A plane with its invalid pixels as NaN, for the flow and the warp.
image_buffer<float> with_nan_holes(const plane_image& img, int w, int h) {
    image_buffer<float> out(w, h);
    for (std::size_t i = 0; i < out.pixels.size(); ++i)
        out.pixels[i] = img.valid[i] ? img.value[i] : std::numeric_limits<float>::quiet_NaN();
    return out;
}

/// Warps the used subframes' planes (A - B, A + B, saturation flags) onto the
/// reference subframe; a pixel without a source becomes invalid.
void align_used_subframes(const any_layout& layout, const capture& cap,
                          const std::vector<int>& used, const alignment_options& options,
                          std::vector<plane_image>& values, std::vector<plane_image>& sums,
                          std::vector<plane_image>& saturation, alignment_report& report) {
    const capture_meta& meta = cap.meta;
    if (cap.intensity.electrons.empty())
        throw align_error(
            "alignment needs the capture's intensity planes (A + B, \"intensity\" in meta.json), "
            "which this capture does not have: A - B differs between heterodyne and homodyne "
            "subframes and cannot be matched by a flow");
    const int w = meta.width, h = meta.height;
    const int ref = reference_subframe(meta);
    const double t_ref = meta.subframes[static_cast<std::size_t>(ref)].start_s;
    const plane_image ref_sum = sums[static_cast<std::size_t>(ref)].value.empty()
                                    ? demultiplexed(layout, meta, cap.intensity, ref)
                                    : sums[static_cast<std::size_t>(ref)];
    const image_buffer<float> ref_intensity = with_nan_holes(ref_sum, w, h);
    report.applied = true;
    report.reference = ref;
    report.subframes.resize(meta.subframes.size());
    for (std::size_t j = 0; j < meta.subframes.size(); ++j)
        report.subframes[j].subframe = static_cast<int>(j);
    // subframes exposed together share one scene, hence one flow
    std::vector<std::pair<double, subframe_alignment>> by_start;
    for (int j : used) {
        const auto u = static_cast<std::size_t>(j);
        const double start = meta.subframes[u].start_s;
        if (start == t_ref) continue;
        const subframe_alignment* a = nullptr;
        for (const auto& [t, found] : by_start)
            if (t == start) a = &found;
        if (!a) {
            const image_buffer<float> moving = with_nan_holes(sums[u], w, h);
            by_start.emplace_back(start,
                                  align_subframe(ref_intensity.view(), moving.view(), options));
            a = &by_start.back().second;
        }
        auto& entry = report.subframes[u];
        entry.warped = true;
        entry.mean_displacement_px = a->mean_displacement_px;
        entry.max_displacement_px = a->max_displacement_px;
        entry.dropped = a->dropped;
        auto warp_in_place = [&](plane_image& img) {
            if (img.value.empty()) return;
            const image_buffer<float> warped = a->apply(with_nan_holes(img, w, h).view());
            for (std::size_t i = 0; i < warped.pixels.size(); ++i) {
                const float v = warped.pixels[i];
                // NaN where the source was invalid, hidden, or outside the frame
                img.valid[i] = std::isfinite(v) ? 1 : 0;
                img.value[i] = std::isfinite(v) ? v : 0.0f;
            }
        };
        warp_in_place(values[u]);
        warp_in_place(sums[u]);
        warp_in_place(saturation[u]);
    }
}

double json_number(const nlohmann::json& j, const char* section, const char* key, double fallback) {
    if (!j.is_object() || !j.contains(section) || !j[section].is_object()) return fallback;
    const auto& s = j[section];
    if (!s.contains(key) || !s[key].is_number()) return fallback;
    const double v = s[key].get<double>();
    return std::isfinite(v) && v >= 0 ? v : fallback;
}

} // namespace

plan_roles find_roles(const capture_meta& meta) {
    plan_roles r;
    std::optional<double> f_h;
    for (std::size_t j = 0; j < meta.subframes.size(); ++j) {
        const auto& s = meta.subframes[j];
        const bool homodyne = same_frequency(s.sensor_frequency_hz, meta.illumination_hz);
        if (!homodyne) {
            if (f_h && !same_frequency(s.sensor_frequency_hz, *f_h)) {
                r.plan_problem = "subframes " + std::to_string(j) +
                                 " and an earlier one use different heterodyne frequencies (" +
                                 std::to_string(s.sensor_frequency_hz) + " Hz and " +
                                 std::to_string(*f_h) +
                                 " Hz); one plan has one heterodyne frequency";
                return r;
            }
            f_h = s.sensor_frequency_hz;
        }
        const int q = quarter_of(s.phase_rad);
        int* slot = nullptr;
        if (q == 0) slot = homodyne ? &r.m0 : &r.h0;
        if (q == 1) slot = homodyne ? &r.m90 : &r.h90;
        if (slot && *slot < 0) *slot = static_cast<int>(j);
    }
    if (!f_h) {
        r.plan_problem =
            "no heterodyne subframe (every sensor frequency equals the illumination frequency " +
            std::to_string(meta.illumination_hz) + " Hz): velocity cannot be measured";
        return r;
    }
    try {
        r.plan = plan_from_frequencies(meta.illumination_hz, *f_h, meta.exposure_s);
    } catch (const plan_error& e) {
        r.plan_problem = e.what();
    }
    return r;
}

closed_form_check check_closed_form(const capture_meta& meta, const plan_roles& roles,
                                    bool quadrature) {
    if (!roles.plan) return {false, roles.plan_problem};
    std::vector<int> used{roles.h0, roles.m0, roles.m90};
    if (quadrature) used.push_back(roles.h90);
    for (int j : used)
        if (j < 0)
            return {false,
                    quadrature
                        ? "the quadrature closed form needs heterodyne and homodyne subframes at "
                          "psi = 0 and pi/2"
                        : "the ratio closed form needs a heterodyne subframe at psi = 0 and "
                          "homodyne subframes at psi = 0 and pi/2"};
    if (pure_fundamental(meta.illumination_harmonics) == 0.0 ||
        pure_fundamental(meta.sensor_harmonics) == 0.0)
        return {
            false,
            "the signals have harmonics (or phase offsets): the closed forms assume pure cosines"};
    const double t0 = meta.subframes[static_cast<std::size_t>(used[0])].start_s;
    for (int j : used)
        if (meta.subframes[static_cast<std::size_t>(j)].start_s != t0)
            return {false, "the subframes start at different times (the scene moves between them)"};
    const auto& plan = *roles.plan;
    for (int j : used) {
        const auto& s = meta.subframes[static_cast<std::size_t>(j)];
        if (same_frequency(s.sensor_frequency_hz, meta.illumination_hz)) continue;
        // beat cycles (f_h - f_g) t_j with f_h - f_g = (l - k) / T
        const double cycles = static_cast<double>(plan.offset()) * s.start_s / plan.exposure_s();
        if (std::fabs(cycles - std::nearbyint(cycles)) > sync_tolerance_cycles)
            return {false, "the heterodyne generator is not phase-synchronous with the exposure: "
                           "(f_h - f_g) t = " +
                               std::to_string(cycles) + " cycles is not an integer"};
    }
    return {true,
            quadrature
                ? "simultaneous, phase-synchronous quadrature subframes: the closed form is exact"
                : "simultaneous, phase-synchronous subframes: the exact ratio inversion holds"};
}

reconstruction reconstruct(const capture& cap, const nlohmann::json& extra,
                           const reconstruct_options& options) {
    const auto started = std::chrono::steady_clock::now();
    const capture_meta& meta = cap.meta;
    const any_layout layout = layout_of(meta);
    layout.validate(meta, cap.raw.planes);
    const plan_roles roles = find_roles(meta);
    if (!roles.plan) throw domain_error(roles.plan_problem);
    if (!(options.min_snr >= 0) || !(options.max_speed_mps > 0))
        throw domain_error("min_snr must be >= 0 and max_speed_mps > 0");

    reconstruction out;
    out.width = meta.width;
    out.height = meta.height;
    out.plan = *roles.plan;
    out.requested = options.estimator;

    // ---- which estimator ------------------------------------------------------------------
    const auto ratio_check = check_closed_form(meta, roles, false);
    const auto quad_check = check_closed_form(meta, roles, true);
    auto require_roles = [&](bool quadrature) {
        if (roles.h0 < 0 || roles.m0 < 0 || roles.m90 < 0 || (quadrature && roles.h90 < 0))
            throw domain_error(std::string("estimator ") + to_string(options.estimator) +
                               " needs heterodyne psi = 0" + (quadrature ? " and pi/2" : "") +
                               " and homodyne psi = 0 and pi/2 subframes; this capture has " +
                               (roles.h0 < 0    ? "no heterodyne psi = 0"
                                : roles.m0 < 0  ? "no homodyne psi = 0"
                                : roles.m90 < 0 ? "no homodyne psi = pi/2"
                                                : "no heterodyne psi = pi/2") +
                               " subframe");
    };
    switch (options.estimator) {
    case estimator_kind::automatic:
        if (quad_check.exact) {
            out.used = estimator_kind::quadrature;
            out.choice = quad_check.reason;
        } else if (ratio_check.exact) {
            out.used = estimator_kind::ratio;
            out.choice = ratio_check.reason;
        } else {
            out.used = estimator_kind::fit;
            out.choice = "model fit: " + (roles.h0 >= 0 && roles.m0 >= 0 && roles.m90 >= 0
                                              ? ratio_check.reason
                                              : quad_check.reason);
        }
        break;
    case estimator_kind::ratio:
    case estimator_kind::linear:
        require_roles(false);
        out.used = options.estimator;
        out.choice = "requested";
        if (!ratio_check.exact)
            out.warnings.push_back(ratio_check.reason + ": the ratio is biased");
        if (options.estimator == estimator_kind::linear)
            out.warnings.push_back("the linear formula errs by |r|, 1 % at " +
                                   std::to_string(out.plan.linear_error_speed_mps(0.01)) + " m/s");
        break;
    case estimator_kind::quadrature:
        require_roles(true);
        out.used = estimator_kind::quadrature;
        out.choice = "requested";
        if (!quad_check.exact)
            out.warnings.push_back(quad_check.reason + ": the quadrature ratio is biased");
        break;
    case estimator_kind::fit:
        out.used = estimator_kind::fit;
        out.choice = "requested";
        break;
    }
    if (out.used == estimator_kind::fit && meta.subframes.size() < 3)
        throw domain_error("the model fit needs at least 3 subframes; the capture has " +
                           std::to_string(meta.subframes.size()));

    // ---- demultiplex -------------------------------------------------------------------------
    std::vector<int> used;
    if (out.used == estimator_kind::fit) {
        for (std::size_t j = 0; j < meta.subframes.size(); ++j)
            used.push_back(static_cast<int>(j));
    } else {
        used = {roles.h0, roles.m0, roles.m90};
        if (out.used == estimator_kind::quadrature) used.push_back(roles.h90);
    }
    const std::size_t npix =
        static_cast<std::size_t>(meta.width) * static_cast<std::size_t>(meta.height);
    const bool have_intensity = !cap.intensity.electrons.empty();
    std::vector<plane_image> values(meta.subframes.size()), sums(meta.subframes.size()),
        saturation(meta.subframes.size());
    raw_planes saturation_raw;
    if (have_intensity && meta.full_well_e) {
        // flag each raw sample whose fuller bucket, (A + B + |A - B|) / 2, reached the well
        saturation_raw = cap.raw;
        const double limit = *meta.full_well_e * (1.0 - saturation_margin);
        for (std::size_t i = 0; i < saturation_raw.electrons.size(); ++i) {
            const double d = cap.raw.electrons[i], s = cap.intensity.electrons[i];
            saturation_raw.electrons[i] = 0.5 * (s + std::fabs(d)) >= limit ? 1.0f : 0.0f;
        }
    }
    for (int j : used) {
        const auto u = static_cast<std::size_t>(j);
        values[u] = demultiplexed(layout, meta, cap.raw, j);
        if (have_intensity) sums[u] = demultiplexed(layout, meta, cap.intensity, j);
        if (!saturation_raw.electrons.empty())
            saturation[u] = demultiplexed(layout, meta, saturation_raw, j);
    }
    if (options.align) {
        const auto align_started = std::chrono::steady_clock::now();
        align_used_subframes(layout, cap, used, options.alignment, values, sums, saturation,
                             out.alignment);
        out.alignment.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - align_started).count();
    }

    // ---- noise model: var(A - B) = A + B + 2 read^2 + 2 q^2 / 12 --------------------------
    const double read_e = json_number(extra, "sensor", "read_noise_e", 0.0);
    const double step_e = json_number(extra, "sensor", "adc_step_e", 0.0);
    out.noise_read_e = read_e;
    const double floor_var = 2.0 * read_e * read_e + 2.0 * step_e * step_e / 12.0;
    // A simulated capture that says it has no noise is exact: no noise floor.
    const bool noise_free =
        extra.is_object() && extra.contains("simulation") && extra["simulation"].is_object() &&
        extra["simulation"].contains("noise") && extra["simulation"]["noise"] == false;
    const bool have_sigma = have_intensity && !noise_free;
    auto sigma_at = [&](std::size_t i) {
        if (!have_sigma) return 0.0;
        double var = 0.0;
        for (int j : used)
            var += std::max(0.0, static_cast<double>(sums[static_cast<std::size_t>(j)].value[i]));
        return std::sqrt(var / static_cast<double>(used.size()) + floor_var);
    };

    // ---- per-pixel estimation ----------------------------------------------------------------
    const frequency_plan plan = out.plan;
    const double T = meta.exposure_s;
    const double t_ref = meta.reference_time_s;
    // the nominal fundamentals g_1 c_1 scale every A - B of the model
    const double gain =
        (meta.illumination_harmonics.empty() ? 1.0 : meta.illumination_harmonics[0].amplitude) *
        (meta.sensor_harmonics.empty() ? 1.0 : meta.sensor_harmonics[0].amplitude);
    if (!(gain > 0) || !std::isfinite(gain))
        throw domain_error(
            "the fundamental amplitudes of \"illumination.harmonics\" and \"sensor_harmonics\" "
            "must be positive; their product is " +
            std::to_string(gain));

    std::optional<pixel_fitter<harmonic_series, harmonic_series>> fitter;
    if (out.used == estimator_kind::fit) {
        const measurement_model<harmonic_series, harmonic_series> model{
            meta.illumination_hz, T, series_of(meta.sensor_harmonics),
            series_of(meta.illumination_harmonics), 1.0};
        std::vector<exposure_window> windows;
        for (const auto& s : meta.subframes)
            windows.push_back(model.window(s.sensor_frequency_hz, s.phase_rad, s.start_s));
        fit_options fo;
        fo.max_speed_mps = options.max_speed_mps;
        // measurements are divided by each pixel's sigma, so unit noise fits them all
        fo.noise_sigma = have_sigma ? 1.0 : 0.0;
        fitter.emplace(model, std::move(windows), t_ref, fo);
    }

    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    out.velocity_mps.assign(npix, nan);
    out.depth_m.assign(npix, nan);
    out.amplitude.assign(npix, nan);
    out.reason.assign(npix, pixel_reason::ok);

    auto t_mid_of = [&](int j) {
        return meta.subframes[static_cast<std::size_t>(j)].start_s + 0.5 * T;
    };
    const double t_mid_phase = roles.m0 >= 0 ? t_mid_of(roles.m0) : 0.0;

    // The closed forms run in the SIMD pixel kernels when the library has them;
    // the per-pixel checks below then only read their maps.
    struct kernel_maps {
        std::vector<float> velocity, depth, amplitude, phase;
        std::vector<std::uint8_t> reason;
    };
    std::optional<kernel_maps> km;
#ifdef DTOF_TOOL_HAVE_KERNELS
    if (out.used == estimator_kind::ratio || out.used == estimator_kind::quadrature) {
        km.emplace();
        km->velocity.assign(npix, nan);
        km->depth.assign(npix, nan);
        km->amplitude.assign(npix, nan);
        km->phase.assign(npix, nan);
        km->reason.assign(npix, 0);
        const int W = meta.width, H = meta.height;
        auto in = [&](int j) {
            return image_view<const float>(values[static_cast<std::size_t>(j)].value.data(), W, H);
        };
        const kernels::corrected_maps maps{image_view<float>(km->velocity.data(), W, H),
                                           image_view<float>(km->phase.data(), W, H),
                                           image_view<float>(km->depth.data(), W, H),
                                           image_view<float>(km->amplitude.data(), W, H),
                                           image_view<std::uint8_t>(km->reason.data(), W, H)};
        kernels::pixel_options po;
        po.max_speed_mps = static_cast<float>(options.max_speed_mps);
        const int threads = std::max(
            1, options.threads > 0 ? options.threads
                                   : static_cast<int>(std::thread::hardware_concurrency()));
        kernels::row_pool pool(static_cast<unsigned>(threads));
        po.pool = &pool;
        const auto pc = kernels::plan_constants::of(plan);
        if (out.used == estimator_kind::quadrature)
            kernels::dispatched::corrected_depth(
                pc,
                kernels::quadrature_planes<float>{in(roles.h0), in(roles.h90), in(roles.m0),
                                                  in(roles.m90)},
                maps, t_mid_phase - t_ref, po);
        else
            kernels::dispatched::corrected_depth(
                pc, kernels::ratio_depth_planes<float>{in(roles.h0), in(roles.m0), in(roles.m90)},
                maps, t_mid_phase - t_ref, po);
    }
#endif

    auto solve_pixel = [&](std::size_t i) {
        for (int j : used) {
            const auto u = static_cast<std::size_t>(j);
            if (!values[u].valid[i]) return pixel_reason::no_data;
        }
        for (int j : used) {
            const auto u = static_cast<std::size_t>(j);
            if (!saturation[u].value.empty() && !(saturation[u].value[i] == 0.0f))
                return pixel_reason::saturated;
        }
        const double sigma = sigma_at(i);
        const double threshold = options.min_snr * sigma;
        auto at = [&](int j) {
            return static_cast<double>(values[static_cast<std::size_t>(j)].value[i]);
        };
        double v = 0, depth = 0, amp = 0;
        if (out.used == estimator_kind::fit) {
            std::vector<double> y(used.size());
            const double scale = sigma > 0 ? sigma : 1.0;
            for (std::size_t k = 0; k < used.size(); ++k)
                y[k] = at(used[k]) / scale;
            const fit_result f = fitter->fit(y);
            switch (f.status) {
            case fit_status::ok:
                break;
            case fit_status::ambiguous:
                return pixel_reason::ambiguous;
            case fit_status::not_converged:
                return pixel_reason::not_converged;
            case fit_status::no_signal:
                return pixel_reason::low_signal;
            }
            v = f.velocity_mps;
            depth = f.depth_m;
            amp = f.amplitude * scale;
            if (!(amp * gain * 0.5 * T >= threshold) || amp == 0.0) return pixel_reason::low_signal;
        } else {
            const double m0 = at(roles.m0), m90 = at(roles.m90), h0 = at(roles.h0);
            const double denominator =
                out.used == estimator_kind::quadrature ? std::hypot(m0, m90) : std::fabs(m0);
            if (denominator == 0.0 || denominator < threshold) return pixel_reason::low_signal;
            if (km) {
                const std::uint8_t why = km->reason[i];
                if (why & kernels::reason::not_finite) return pixel_reason::no_data;
                if (why & kernels::reason::saturated) return pixel_reason::saturated;
                if (why & (kernels::reason::zero_signal | kernels::reason::low_amplitude))
                    return pixel_reason::low_signal;
                if (why != kernels::reason::none) return pixel_reason::out_of_range;
                out.velocity_mps[i] = km->velocity[i];
                out.depth_m[i] = km->depth[i];
                out.amplitude[i] = static_cast<float>(km->amplitude[i] / gain);
                return pixel_reason::ok;
            }
            double r = 0;
            if (out.used == estimator_kind::quadrature) {
                const double h90 = at(roles.h90);
                const double mag = std::hypot(m0, m90);
                if (mag == 0.0 || mag < threshold) return pixel_reason::low_signal;
                r = quadrature_ratio(h0, h90, m0, m90);
            } else {
                if (m0 == 0.0 || std::fabs(m0) < threshold) return pixel_reason::low_signal;
                r = h0 / m0;
            }
            double dw = 0;
            if (out.used == estimator_kind::linear) {
                dw = -r * plan.beat_rad_s();
            } else {
                if (!(r < 1.0)) return pixel_reason::out_of_range;
                dw = doppler_shift_of_ratio(plan, r);
            }
            v = plan.velocity_of_shift(dw);
            const auto ph = homodyne_phase(m0, m90);
            depth = corrected_depth(plan, ph.phase_rad, dw, t_mid_phase, t_ref);
            amp = amplitude_of_magnitude(plan, ph.magnitude, dw) / gain;
        }
        if (!std::isfinite(v) || std::fabs(v) > options.max_speed_mps)
            return pixel_reason::out_of_range;
        out.velocity_mps[i] = static_cast<float>(v);
        out.depth_m[i] = static_cast<float>(depth);
        out.amplitude[i] = static_cast<float>(amp);
        return pixel_reason::ok;
    };

    // rows in parallel; results do not depend on the thread count
    const int threads =
        std::max(1, options.threads > 0 ? options.threads
                                        : static_cast<int>(std::thread::hardware_concurrency()));
    std::atomic<int> next_row{0}, rows_done{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto worker = [&] {
        try {
            for (int y = next_row++; y < meta.height; y = next_row++) {
                for (int x = 0; x < meta.width; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y) * meta.width + x;
                    out.reason[i] = solve_pixel(i);
                }
                ++rows_done;
            }
        } catch (...) {
            std::lock_guard lock(failure_mutex);
            if (!failure) failure = std::current_exception();
            next_row = meta.height;
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < std::min(threads, meta.height); ++t)
        pool.emplace_back(worker);
    if (options.progress && !pool.empty()) {
        while (rows_done < meta.height && !failure) {
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
            options.progress(static_cast<double>(rows_done) / meta.height);
        }
    } else {
        worker();
    }
    for (auto& t : pool)
        t.join();
    if (failure) std::rethrow_exception(failure);

    for (std::size_t i = 0; i < npix; ++i) {
        const auto r = out.reason[i];
        ++out.counts[static_cast<std::size_t>(r)];
        if (r != pixel_reason::ok) out.velocity_mps[i] = out.depth_m[i] = out.amplitude[i] = nan;
    }
    if (options.denoise) {
        const auto denoise_started = std::chrono::steady_clock::now();
        const int W = meta.width, H = meta.height;
        const velocity_guides guides{image_view<const float>(out.amplitude.data(), W, H),
                                     image_view<const float>(out.depth_m.data(), W, H)};
        const denoised_velocity d = denoise_velocity(
            image_view<const float>(out.velocity_mps.data(), W, H), guides, options.denoising);
        out.raw_velocity_mps = out.velocity_mps;
        out.velocity_mps = d.velocity.pixels;
        out.denoising.applied = true;
        out.denoising.noise_sigma_mps = d.noise_sigma;
        out.denoising.reference_amplitude = d.reference_amplitude;
        out.denoising.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - denoise_started)
                .count();
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (options.progress) options.progress(1.0);
    return out;
}

error_stats stats_of(std::vector<double> e) {
    error_stats s;
    s.count = e.size();
    if (e.empty()) {
        s.median_abs = s.rmse = s.p95_abs = s.median = s.max_abs =
            std::numeric_limits<double>::quiet_NaN();
        return s;
    }
    double sq = 0;
    for (double v : e)
        sq += v * v;
    s.rmse = std::sqrt(sq / static_cast<double>(e.size()));
    std::vector<double> sorted = e;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    s.median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    for (double& v : e)
        v = std::fabs(v);
    std::sort(e.begin(), e.end());
    s.median_abs = n % 2 ? e[n / 2] : 0.5 * (e[n / 2 - 1] + e[n / 2]);
    // nearest-rank percentile
    const std::size_t rank = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(n)));
    s.p95_abs = e[std::max<std::size_t>(rank, 1) - 1];
    s.max_abs = e.back();
    return s;
}

namespace {
truth_comparison compare_velocity(const reconstruction& r, const std::vector<float>& velocity,
                                  const io::capture_truth& truth) {
    truth_comparison c;
    const std::size_t n = static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height);
    if (truth.width != r.width || truth.height != r.height)
        throw domain_error("the truth is " + std::to_string(truth.width) + " x " +
                           std::to_string(truth.height) + " but the capture is " +
                           std::to_string(r.width) + " x " + std::to_string(r.height));
    std::vector<double> ev, ed;
    for (std::size_t i = 0; i < n; ++i) {
        const bool has_v = !truth.velocity_mps.empty() && std::isfinite(truth.velocity_mps[i]);
        const bool has_d = !truth.depth_m.empty() && std::isfinite(truth.depth_m[i]);
        if (!has_v && !has_d) continue;
        ++c.truth_pixels;
        if (r.reason[i] != pixel_reason::ok) continue;
        ++c.valid_pixels;
        if (has_v) ev.push_back(static_cast<double>(velocity[i]) - truth.velocity_mps[i]);
        if (has_d) ed.push_back(static_cast<double>(r.depth_m[i]) - truth.depth_m[i]);
    }
    c.velocity = stats_of(std::move(ev));
    c.depth = stats_of(std::move(ed));
    return c;
}
} // namespace

truth_comparison compare(const reconstruction& r, const io::capture_truth& truth) {
    return compare_velocity(r, r.velocity_mps, truth);
}

truth_comparison compare_before_denoising(const reconstruction& r, const io::capture_truth& truth) {
    return compare_velocity(r, r.raw_velocity_mps.empty() ? r.velocity_mps : r.raw_velocity_mps,
                            truth);
}

std::string format_comparison(const truth_comparison& c) {
    char buf[256];
    std::string s = "error against the truth (valid pixels)\n";
    std::snprintf(buf, sizeof buf, "  %-16s %12s %12s %12s\n", "", "median |e|", "RMSE", "p95 |e|");
    s += buf;
    std::snprintf(buf, sizeof buf, "  %-16s %12.4g %12.4g %12.4g\n", "velocity [m/s]",
                  c.velocity.median_abs, c.velocity.rmse, c.velocity.p95_abs);
    s += buf;
    std::snprintf(buf, sizeof buf, "  %-16s %12.4g %12.4g %12.4g\n", "depth [m]",
                  c.depth.median_abs, c.depth.rmse, c.depth.p95_abs);
    s += buf;
    std::snprintf(buf, sizeof buf, "  valid pixels: %.1f %% (%zu of %zu with a surface)\n",
                  100.0 * c.valid_fraction(), c.valid_pixels, c.truth_pixels);
    s += buf;
    return s;
}

namespace {
nlohmann::json stats_json(const error_stats& s) {
    return {{"count", s.count},     {"median_abs", s.median_abs}, {"rmse", s.rmse},
            {"p95_abs", s.p95_abs}, {"median", s.median},         {"max_abs", s.max_abs}};
}
} // namespace

nlohmann::json describe(const reconstruction& r, const reconstruct_options& o,
                        const std::optional<truth_comparison>& c) {
    nlohmann::json j;
    j["format"] = "dtof-result";
    j["version"] = 1;
    j["library_version"] = DTOF_VERSION;
    j["plan"] = {{"k", r.plan.k},
                 {"l", r.plan.l},
                 {"exposure_s", r.plan.exposure_s()},
                 {"illumination_hz", r.plan.illumination_hz()},
                 {"heterodyne_hz", r.plan.heterodyne_hz()}};
    j["estimator"] = {{"requested", to_string(r.requested)},
                      {"used", to_string(r.used)},
                      {"choice", r.choice},
                      {"warnings", r.warnings}};
    j["options"] = {{"min_snr", o.min_snr},
                    {"max_speed_mps", o.max_speed_mps},
                    {"read_noise_e", r.noise_read_e}};
    nlohmann::json invalid = nlohmann::json::object();
    for (int k = 1; k < pixel_reason_count; ++k)
        invalid[to_string(static_cast<pixel_reason>(k))] = r.counts[static_cast<std::size_t>(k)];
    j["pixels"] = {
        {"total", static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height)},
        {"valid", r.valid()},
        {"invalid", invalid}};
    j["options"]["align"] = o.align;
    j["options"]["denoise"] = o.denoise;
    if (r.alignment.applied) {
        nlohmann::json subs = nlohmann::json::array();
        for (const auto& e : r.alignment.subframes)
            subs.push_back({{"subframe", e.subframe},
                            {"warped", e.warped},
                            {"mean_displacement_px", e.mean_displacement_px},
                            {"max_displacement_px", e.max_displacement_px},
                            {"dropped_pixels", e.dropped}});
        const auto& a = o.alignment;
        j["alignment"] = {{"method", "pyramidal Lucas-Kanade flow on sqrt(A + B), bilinear warp"},
                          {"reference_subframe", r.alignment.reference},
                          {"subframes", subs},
                          {"flow",
                           {{"levels", a.flow.levels},
                            {"window_sigma_px", a.flow.window_sigma_px},
                            {"iterations", a.flow.iterations},
                            {"regularization", a.flow.regularization},
                            {"median_radius", a.flow.median_radius},
                            {"rest_margin", a.flow.rest_margin}}},
                          {"occlusion_check", a.occlusion_check},
                          {"consistency_tolerance_px", a.consistency_tolerance_px}};
    }
    if (r.denoising.applied) {
        const auto& d = o.denoising;
        j["denoise"] = {{"method", "binning non-local means, amplitude and depth guides"},
                        {"noise_sigma_mps", r.denoising.noise_sigma_mps},
                        {"reference_amplitude", r.denoising.reference_amplitude},
                        {"bin", d.bin},
                        {"patch_radius", d.patch_radius},
                        {"search_radius", d.search_radius},
                        {"strength", d.strength},
                        {"guided_strength", d.guided_strength},
                        {"depth_scale_m", d.depth_scale_m}};
    }
    j["timings_s"] = {{"estimate", r.seconds}};
    if (r.alignment.applied) j["timings_s"]["align"] = r.alignment.seconds;
    if (r.denoising.applied) j["timings_s"]["denoise"] = r.denoising.seconds;
    j["units"] = {{"velocity", "m/s, towards the camera positive"},
                  {"depth", "m, along the pixel's ray, at reference_time_s"},
                  {"amplitude", "electrons per second (the model's a)"}};
    if (c) {
        j["errors"] = {{"velocity_mps", stats_json(c->velocity)},
                       {"depth_m", stats_json(c->depth)},
                       {"truth_pixels", c->truth_pixels},
                       {"valid_pixels", c->valid_pixels},
                       {"valid_fraction", c->valid_fraction()}};
    }
    return j;
}

} // namespace dtof::tool
