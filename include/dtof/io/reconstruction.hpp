#pragma once
// A reconstruction (dtof/pipeline) as a result folder: the maps, their sigma
// maps and reason.npy, the PNGs, and result.json describing what was done
// (docs/capture-format.md, "A result folder"). Needs dtof::io.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "../calibrate/calibration.hpp"
#include "../pipeline/compare.hpp"
#include "../pipeline/noise_limit.hpp"
#include "../pipeline/options.hpp"
#include "../pipeline/reconstruction.hpp"
#include "capture.hpp"
#include "result.hpp"

#ifndef DTOF_VERSION
#define DTOF_VERSION "0.1.0"
#endif

namespace dtof::io {

/// The capture's truth as the comparison takes it (the same maps type).
inline const truth_maps& truth_of(const capture_truth& t) {
    return t;
}

inline nlohmann::json describe(const error_stats& s) {
    return {{"count", s.count},
            {"median_abs", s.median_abs},
            {"rmse", s.rmse},
            {"p95_abs", s.p95_abs},
            {"median", s.median},
            {"max_abs", s.max_abs},
            {"median_sigma", s.median_sigma},
            {"z_std", s.z_std},
            {"beyond_4_sigma", s.beyond_4_sigma}};
}

inline nlohmann::json describe(const pixel_set_errors& c, const char* over) {
    return {{"over", over},
            {"velocity_mps", describe(c.velocity)},
            {"depth_m", describe(c.depth)},
            {"truth_pixels", c.truth_pixels},
            {"valid_pixels", c.valid_pixels},
            {"valid_fraction", c.valid_fraction()}};
}

/// The steady pixels' errors at the top level, the unsteady ones under
/// "unsteady".
inline nlohmann::json describe(const truth_comparison& c) {
    nlohmann::json j = describe(static_cast<const pixel_set_errors&>(c),
                                "steady pixels (one surface throughout the capture) where the "
                                "result is valid");
    j["unsteady"] = describe(c.unsteady, "unsteady pixels (an edge crosses them during the "
                                         "capture; truth at the reference time) where the "
                                         "result is valid");
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& o : c.objects) {
        nlohmann::json e = describe(o, "steady pixels of this object where the result is valid");
        e["name"] = o.name;
        e["truth_median_velocity_mps"] = o.truth_median_velocity_mps;
        e["estimate_median_velocity_mps"] = o.estimate_median_velocity_mps;
        objects.push_back(std::move(e));
    }
    j["objects"] = std::move(objects);
    return j;
}

/// The calibration a reconstruction applied, as result.json names it.
struct calibration_use {
    std::string path; ///< the calibration folder
    calibration_method method = calibration_method::rig_model;
    std::string created_utc;
};

inline nlohmann::json describe(const calibration_use& u) {
    return {{"path", u.path}, {"method", to_string(u.method)}, {"created_utc", u.created_utc}};
}

/// result.json's content; "calibration" names the calibration applied, if
/// any, and what it changed.
inline nlohmann::json describe(const reconstruction& r, const reconstruct_options& o,
                               const std::optional<truth_comparison>& c = std::nullopt,
                               const std::optional<calibration_use>& calibration = std::nullopt) {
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
                      {"warnings", r.warnings},
                      {"simd_kernels", r.used_kernels}};
    j["options"] = {{"min_snr", o.min_snr},
                    {"max_speed_mps", o.max_speed_mps},
                    {"align", o.align},
                    {"denoise", o.denoise},
                    {"not_applied", r.not_applied}};
    j["noise"] = {{"source", to_string(r.noise.source)},
                  {"method", r.noise.method},
                  {"model", "var(A - B) = shot_gain * level + floor_e2 [electrons^2]"},
                  {"level", r.noise.source == noise_source::intensity
                                ? "A + B of the sample [electrons]"
                                : "homodyne magnitude of the pixel [electrons]"},
                  {"shot_gain", r.noise.shot_gain},
                  {"floor_e2", r.noise.floor_e2}};
    if (r.noise.source == noise_source::estimated || r.noise.source == noise_source::unknown)
        j["noise"]["estimate"] = {{"samples", r.noise.samples},
                                  {"bins", r.noise.bins},
                                  {"textured_bins_set_aside", r.noise.textured_bins},
                                  {"worst_bin_misfit", r.noise.worst_bin_misfit}};
    j["sigma_maps"] = {
        {"files", {"velocity_sigma.npy", "depth_sigma.npy"}},
        {"describe", r.denoising.applied && !r.sigma_describes_denoised
                         ? "the raw estimate before denoising (velocity.npy is denoised)"
                         : "the estimate in velocity.npy and depth.npy"},
        {"method", r.used == estimator_kind::fit
                       ? "covariance of the model fit at the estimate (Jacobian sandwich)"
                       : "first-order propagation of the measurement noise (delta method)"}};
    const auto& vn = r.velocity_noise;
    j["velocity_noise"] = {
        {"over", "valid pixels with a finite velocity sigma"},
        {"map", vn.of_denoised || !r.denoising.applied ? "velocity.npy" : "the raw estimate"},
        {"pixels", vn.pixels},
        {"median_sigma_mps", vn.median_sigma_mps},
        {"speed_rms_mps", vn.speed_rms_mps},
        {"speed_rms_method", "sqrt(max(0, mean(v^2 - sigma^2)))"},
        {"resolution_mps", vn.resolution_mps},
        {"noise_limited", vn.noise_limited}};
    nlohmann::json invalid = nlohmann::json::object();
    for (int k = 1; k < pixel_reason_count; ++k)
        invalid[std::string(to_string(static_cast<pixel_reason>(k)))] =
            r.counts[static_cast<std::size_t>(k)];
    nlohmann::json codes = nlohmann::json::object();
    for (int k = 0; k < pixel_reason_count; ++k)
        codes[std::to_string(k)] = std::string(to_string(static_cast<pixel_reason>(k)));
    j["pixels"] = {
        {"total", r.pixels()}, {"valid", r.valid()}, {"invalid", invalid}, {"reason_codes", codes}};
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
                            {"finest_iterations", a.flow.finest_iterations},
                            {"regularization", a.flow.regularization},
                            {"median_radius", a.flow.median_radius},
                            {"rest_margin", a.flow.rest_margin}}},
                          {"occlusion_check", a.occlusion_check},
                          {"consistency_tolerance_px", a.consistency_tolerance_px}};
    }
    if (r.denoising.applied) {
        const auto& d = o.denoising;
        const auto& pl = o.pooling;
        if (r.denoising.pooled)
            j["denoise"] = {{"method", "pooled: velocity and depth from the measurements of "
                                       "similar pixels (phase and amplitude kernels)"},
                            {"noise_sigma_mps", r.denoising.noise_sigma_mps},
                            {"reference_amplitude", r.denoising.reference_amplitude},
                            {"search_radius", pl.search_radius},
                            {"depth_strength", pl.depth_strength},
                            {"amplitude_scale", pl.amplitude_scale}};
        else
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
    j["timings_s"] = {{"demultiplex", r.seconds.demultiplex},
                      {"noise", r.seconds.noise},
                      {"estimate", r.seconds.estimate},
                      {"total", r.seconds.total}};
    if (r.alignment.applied) j["timings_s"]["align"] = r.seconds.align;
    if (r.denoising.applied) j["timings_s"]["denoise"] = r.seconds.denoise;
    j["units"] = {{"velocity", "m/s, towards the camera positive"},
                  {"depth", "m, along the pixel's ray, at reference_time_s"},
                  {"amplitude", "electrons per second (the model's a)"},
                  {"velocity_sigma", "m/s, 1-sigma"},
                  {"depth_sigma", "m, 1-sigma"},
                  {"reason", "uint8 codes, see pixels.reason_codes"}};
    if (c) j["errors"] = describe(*c);
    if (calibration) {
        j["calibration"] = describe(*calibration);
        j["calibration"]["applied"] = r.calibration_applied;
    }
    return j;
}

/// The result folder's maps of a reconstruction.
inline result_maps maps_of(const reconstruction& r) {
    result_maps m;
    static_cast<velocity_depth_maps&>(m) = r;
    m.velocity_sigma_mps = r.velocity_sigma_mps;
    m.depth_sigma_m = r.depth_sigma_m;
    m.reason = image_buffer<std::uint8_t>(r.reason.width, r.reason.height);
    for (std::size_t i = 0; i < r.reason.pixels.size(); ++i)
        m.reason.pixels[i] = static_cast<std::uint8_t>(r.reason.pixels[i]);
    return m;
}

/// The sheet's notes for `r`: the pixel counts and the velocity's median
/// sigma against the speeds present, each saying over which pixels.
inline std::vector<std::string> sheet_notes(const reconstruction& r) {
    std::vector<std::string> notes;
    char buf[320];
    std::snprintf(buf, sizeof buf, "estimator %s; valid pixels %zu of %zu%s",
                  std::string(to_string(r.used)).c_str(), r.valid(), r.pixels(),
                  !r.denoising.applied ? ""
                  : r.denoising.pooled ? "; velocity and depth pooled over similar pixels"
                                       : "; velocity denoised (binning non-local means)");
    notes.emplace_back(buf);
    if (auto line = velocity_noise_line(r.velocity_noise, r.denoising.applied); !line.empty())
        notes.push_back(std::move(line));
    if (r.denoising.applied && !r.sigma_describes_denoised)
        notes.emplace_back("the velocity sigma map describes the raw estimate, before denoising");
    return notes;
}

/// Writes `r` as a result folder (atomically, write_result); `info` is
/// describe(r, ...) plus whatever the caller adds. `images` sets the
/// display ranges (unset: from the data); its notes, if empty, become
/// sheet_notes(r), and the amplitude unit is the reconstruction's.
inline void write_reconstruction(const std::filesystem::path& dir, const reconstruction& r,
                                 const nlohmann::json& info, result_images images = {},
                                 bool overwrite = true) {
    images.amplitude_unit = "e-/s";
    if (images.notes.empty()) images.notes = sheet_notes(r);
    if (images.sheet_title.empty())
        images.sheet_title =
            info.is_object() && info.contains("capture") && info["capture"].is_string()
                ? "reconstruction of " + info["capture"].get<std::string>()
                : "reconstruction";
    // The maps as they stand (maps_of would copy them); the reason codes are
    // the enum's bytes, its underlying type being the npy file's uint8.
    static_assert(std::is_same_v<std::underlying_type_t<pixel_reason>, std::uint8_t>);
    const std::span<const std::uint8_t> reason(
        reinterpret_cast<const std::uint8_t*>(r.reason.pixels.data()), r.reason.pixels.size());
    detail::write_result_parts(dir,
                               {r, r.velocity_sigma_mps, r.depth_sigma_m, reason, r.reason.width,
                                r.reason.height, &r.raw_velocity_mps},
                               info, images, overwrite);
}

} // namespace dtof::io
