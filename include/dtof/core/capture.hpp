#pragma once
// The in-memory form of a capture folder (capture-format.md, version 1):
// what was measured, when, with which sensor reference, and where each
// subframe sits in the raw planes. Core headers only; reading and writing
// meta.json / raw.npy is dtof/io/capture.hpp.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "signal.hpp"
#include "view.hpp"

namespace dtof {

/// Which pixels of a plane carry a subframe (checkerboard: even = (x + y) % 2 == 0).
enum class pixel_set { all, even, odd };

/// A layout's own settings, for one subframe or for the whole capture
/// (capture-format.md, "Layout parameters"): numbers or strings by key, kept
/// by the capture format and handed to the layout, which alone says what
/// they mean (a mosaic's "cell", a pattern's period). The built-in layouts
/// take none.
class layout_parameters {
  public:
    using value = std::variant<double, std::string>;
    using map = std::map<std::string, value, std::less<>>;

    bool empty() const { return values_.empty(); }
    std::size_t size() const { return values_.size(); }
    bool contains(std::string_view key) const { return values_.find(key) != values_.end(); }
    const map& items() const { return values_; }

    layout_parameters& set(std::string key, double v) {
        values_[std::move(key)] = v;
        return *this;
    }
    layout_parameters& set(std::string key, std::string v) {
        values_[std::move(key)] = std::move(v);
        return *this;
    }
    layout_parameters& set(std::string key, const char* v) {
        return set(std::move(key), std::string(v));
    }

    /// The number under `key`, or nullptr if absent or not a number.
    const double* number(std::string_view key) const {
        auto it = values_.find(key);
        return it == values_.end() ? nullptr : std::get_if<double>(&it->second);
    }
    /// The string under `key`, or nullptr if absent or not a string.
    const std::string* text(std::string_view key) const {
        auto it = values_.find(key);
        return it == values_.end() ? nullptr : std::get_if<std::string>(&it->second);
    }

    friend bool operator==(const layout_parameters&, const layout_parameters&) = default;

  private:
    map values_;
};

/// One subframe: the sensor reference cos(2 pi f t + phase) over [start, start + T].
struct subframe {
    double sensor_frequency_hz = 0.0;
    double phase_rad = 0.0;
    double start_s = 0.0;
    int plane = 0;
    pixel_set pixels = pixel_set::all;
    int sensor = 0; ///< dual-sensor layout: 0 or 1
    /// What the layout needs to know beyond plane, pixels and sensor (a
    /// mosaic's cell); meta.json's "layout_parameters" of the subframe.
    layout_parameters layout_params{};
    friend bool operator==(const subframe&, const subframe&) = default;
};

/// Pinhole intrinsics [pixels].
struct pinhole {
    double focal_px = 0.0;
    double cx = 0.0;
    double cy = 0.0;
    friend bool operator==(const pinhole&, const pinhole&) = default;
};

/// 2x3 affine map (x', y') = (m0 x + m1 y + m2, m3 x + m4 y + m5).
struct affine2 {
    std::array<double, 6> m{1.0, 0.0, 0.0, 0.0, 1.0, 0.0};
    constexpr std::array<double, 2> apply(double x, double y) const {
        return {m[0] * x + m[1] * y + m[2], m[3] * x + m[4] * y + m[5]};
    }
    friend bool operator==(const affine2&, const affine2&) = default;
};

struct capture_meta {
    int width = 0;
    int height = 0;
    double exposure_s = 0.0;
    double illumination_hz = 0.0;
    std::vector<harmonic> illumination_harmonics{{1.0, 0.0}}; ///< n = 1, 2, ...
    std::vector<harmonic> sensor_harmonics{{1.0, 0.0}};       ///< m = 1, 2, ...
    std::string layout = "sequential";
    /// The layout's settings for the whole capture (meta.json's top-level
    /// "layout_parameters").
    layout_parameters layout_params;
    double reference_time_s = 0.0;
    std::vector<subframe> subframes;
    std::optional<pinhole> camera;
    std::optional<affine2> registration; ///< sensor-1 pixel -> sensor-0 pixel
    std::string raw = "raw.npy";
    std::optional<double> gain_e_per_dn; ///< uint16 raw: electrons = gain * (dn - offset)
    std::optional<double> offset_dn;
    /// uint16 raw: a sample at or above this code is saturated (unset: 65535).
    std::optional<int> saturation_dn;
    /// Optional A + B per plane [electrons] (same shape as raw): lets a
    /// reconstruction detect saturated buckets and judge the shot noise.
    std::optional<std::string> intensity;
    std::optional<double> full_well_e; ///< bucket capacity [electrons]
    /// The sensor's noise (capture-format.md, "Noise"): read noise per bucket
    /// (standard deviation), the ADC step and the dark current per bucket.
    /// Absent keys are unknown, not zero.
    std::optional<double> read_noise_e;
    std::optional<double> adc_step_e;
    std::optional<double> dark_current_e_per_s;
    /// true: the planes are exact expectations (a noise-free simulation); a
    /// reconstruction then treats them as exact. Absent or false: noisy.
    bool noise_free = false;

    int plane_count() const {
        int n = 0;
        for (const auto& s : subframes)
            n = s.plane + 1 > n ? s.plane + 1 : n;
        return n;
    }
};

/// Raw planes [planes][height][width], row-major, in electrons (A - B, or
/// A + B for the intensity planes). The name of the plane stack a capture holds.
using raw_planes = plane_stack<float>;

/// A whole capture in memory. `intensity` is empty when the capture has none.
struct capture {
    capture_meta meta;
    raw_planes raw;
    raw_planes intensity;
    /// The digital numbers `raw` was read from (a uint16 raw file; empty
    /// otherwise), electrons = gain_e_per_dn (dn - offset_dn): kept so that a
    /// reconstruction can see samples at the ADC's top code without A + B.
    std::vector<std::uint16_t> raw_dn;
};

} // namespace dtof
