#pragma once
// Phase response calibration (the paper's Sec. 5, "Calibrating Phase
// Response", after Lindner and Kolb 2006). With non-sinusoidal modulation the
// homodyne pair carries harmonics, and phi = atan2(-m_90, m_0) departs from
// the true phase by a periodic "wiggling" error: square-ish signals put
// harmonics 3, 5, 7 into both readings, and the error has periods of pi / 2,
// pi / 4, ... in phi, centimetres of depth at 30 MHz. A sweep of known phases
// (a static target at a known distance, the generator's illumination phase
// stepped over a turn, which moves the target in phase exactly as depth does)
// gives samples (measured, true) from which a curve measured -> true is fitted.
//
// Two models:
//   - fourier: the correction c(phi) = true - measured as a Fourier series of
//     the measured phase, tabulated. Periodic, so continuous across 0 = 2 pi,
//     and the wiggling error is a sum of a few harmonics of phi: this is the
//     better model (see docs/calibration.md for the measured comparison).
//   - polynomial: true as a polynomial of the measured phase on [0, 2 pi), as
//     the paper (fifth order). It cannot follow an error with four periods per
//     turn at low order, and it is discontinuous across the wrap.
//
// The fixed-pattern (zeroth-order) part: each pixel delays its modulation a
// little differently, so its phase reads an extra delta_p; with a shared curve
// C, true = C(measured) - delta_p.
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "../core/view.hpp"
#include "periodic_table.hpp"
#include "polynomial.hpp"
#include "scope.hpp"

namespace dtof {

enum class phase_model { fourier, polynomial };

struct phase_response_options {
    phase_model model = phase_model::fourier;
    /// Harmonics of the correction (fourier) or degree of the polynomial (the paper: 5).
    int order = 12;
    int table_size = 256; ///< lookup-table nodes (fourier)
};

/// One sweep sample: the phase a pixel measured and the phase it truly had [rad].
struct phase_sample {
    double measured_rad = 0.0;
    double true_rad = 0.0;
};

/// A curve from measured to true phase.
class phase_response {
  public:
    /// Uncalibrated: corrections are NaN.
    phase_response() = default;

    static phase_response fit(std::span<const phase_sample> samples,
                              const phase_response_options& options = {}) {
        std::vector<double> measured, target;
        measured.reserve(samples.size());
        target.reserve(samples.size());
        for (const auto& s : samples) {
            if (!std::isfinite(s.measured_rad) || !std::isfinite(s.true_rad)) continue;
            const double m = wrap_phase(s.measured_rad);
            const double c = wrap_signed(s.true_rad - m);
            measured.push_back(m);
            // the polynomial models the true phase itself, unwrapped next to the measured one
            target.push_back(options.model == phase_model::fourier ? c : m + c);
        }
        phase_response r;
        r.model_ = options.model;
        try {
            if (options.model == phase_model::fourier)
                r.table_ = periodic_table(fourier_series::fit(measured, target, options.order),
                                          options.table_size);
            else
                r.polynomial_ = phase_polynomial::fit(measured, target, options.order);
        } catch (const calibration_error& e) {
            throw calibration_error("phase response calibration (" +
                                    std::to_string(measured.size()) + " usable samples of " +
                                    std::to_string(samples.size()) + "): " + e.what());
        }
        r.fitted_ = true;
        return r;
    }

    bool empty() const { return !fitted_; }
    phase_model model() const { return model_; }
    const periodic_table& table() const { return table_; }
    const phase_polynomial& polynomial() const { return polynomial_; }

    /// true - measured [rad] at a measured phase.
    double correction(double measured_rad) const {
        if (!fitted_ || !std::isfinite(measured_rad))
            return std::numeric_limits<double>::quiet_NaN();
        const double m = wrap_phase(measured_rad);
        return model_ == phase_model::fourier ? table_(m) : polynomial_(m) - m;
    }

    /// The true phase of a measured one, in [0, 2 pi).
    double correct(double measured_rad) const {
        const double c = correction(measured_rad);
        return std::isfinite(c) ? wrap_phase(wrap_phase(measured_rad) + c) : c;
    }

  private:
    phase_model model_ = phase_model::fourier;
    periodic_table table_;
    phase_polynomial polynomial_;
    bool fitted_ = false;
};

/// One frame of a phase sweep: the phase every pixel measured and the phase
/// it truly had (from the target's known distance and the generator's phase
/// step), both [rad]. NaN marks pixels without a valid reading.
struct phase_sweep_frame {
    image_view<const float> measured_phase;
    image_view<const float> true_phase;
};

struct phase_calibration_options {
    phase_response_options response{};
    calibration_scope scope = calibration_scope::shared;
    /// Alternations of (fit the shared curve, fit the per-pixel offsets).
    int iterations = 2;
};

/// Phase response of a sensor: a shared curve with per-pixel fixed-pattern
/// offsets, or one curve per pixel (each curve then holds its pixel's offset).
class phase_calibration {
  public:
    phase_calibration() = default;
    /// `curves`: 1 (shared) or width * height; `offsets_rad`: width * height or empty (zeros).
    phase_calibration(int width, int height, std::vector<phase_response> curves,
                      std::vector<float> offsets_rad)
        : width_(width), height_(height), curves_(std::move(curves)),
          offsets_(std::move(offsets_rad)) {
        const std::size_t pixels = width > 0 && height > 0 ? static_cast<std::size_t>(width) *
                                                                 static_cast<std::size_t>(height)
                                                           : 0;
        if (pixels == 0 || (curves_.size() != 1 && curves_.size() != pixels))
            throw calibration_error("phase_calibration: " + std::to_string(curves_.size()) +
                                    " curves for a " + std::to_string(width) + " x " +
                                    std::to_string(height) + " sensor; expected 1 or " +
                                    std::to_string(pixels));
        if (offsets_.empty()) offsets_.assign(pixels, 0.0f);
        if (offsets_.size() != pixels)
            throw calibration_error("phase_calibration: " + std::to_string(offsets_.size()) +
                                    " fixed-pattern offsets for " + std::to_string(pixels) +
                                    " pixels");
    }

    int width() const { return width_; }
    int height() const { return height_; }
    bool shared() const { return curves_.size() == 1; }
    const phase_response& curve(int x, int y) const {
        return shared() ? curves_.front() : curves_[index(x, y)];
    }
    /// delta_p [rad]: what the pixel reads beyond the shared curve (0 per pixel).
    double fixed_pattern_offset(int x, int y) const { return offsets_[index(x, y)]; }

    /// The true phase [0, 2 pi) of pixel (x, y)'s measured phase; NaN if uncalibrated.
    double correct_phase(int x, int y, double measured_rad) const {
        const double c = curve(x, y).correct(measured_rad);
        return std::isfinite(c) ? wrap_phase(c - fixed_pattern_offset(x, y)) : c;
    }

    /// A corrected phase image.
    image_buffer<float> correct(image_view<const float> measured_phase) const {
        require_size(measured_phase, width_, height_, "phase_calibration::correct: measured phase");
        image_buffer<float> out(width_, height_);
        for (int y = 0; y < height_; ++y)
            for (int x = 0; x < width_; ++x)
                out(x, y) = static_cast<float>(correct_phase(x, y, measured_phase(x, y)));
        return out;
    }

    /// Pixels the sweep could not calibrate.
    std::size_t uncalibrated_pixels() const {
        std::size_t n = 0;
        for (std::size_t i = 0; i < offsets_.size(); ++i)
            n += (curves_[shared() ? 0 : i].empty() || !std::isfinite(offsets_[i])) ? 1 : 0;
        return n;
    }

  private:
    std::size_t index(int x, int y) const {
        return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
               static_cast<std::size_t>(x);
    }
    int width_ = 0, height_ = 0;
    std::vector<phase_response> curves_;
    std::vector<float> offsets_;
};

/// Fits the phase response of a sensor from a phase sweep.
/// Shared: the curve from every pixel's samples, then each pixel's offset as
/// the circular mean of C(measured) - true over its frames, alternated so the
/// curve is fitted to samples with the offsets removed. A pixel with no valid
/// sample gets a NaN offset. Per pixel: each pixel's own curve (pixels that
/// cannot be fitted stay uncalibrated).
inline phase_calibration fit_phase_calibration(std::span<const phase_sweep_frame> sweep,
                                               const phase_calibration_options& options = {}) {
    if (sweep.empty()) throw calibration_error("fit_phase_calibration: the sweep has no frames");
    const int w = sweep.front().measured_phase.width, h = sweep.front().measured_phase.height;
    for (std::size_t j = 0; j < sweep.size(); ++j) {
        const std::string frame = "fit_phase_calibration: frame " + std::to_string(j);
        require_size(sweep[j].measured_phase, w, h, frame + " measured phase");
        require_size(sweep[j].true_phase, w, h, frame + " true phase");
    }
    if (w <= 0 || h <= 0) throw calibration_error("fit_phase_calibration: the frames are empty");
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    std::vector<phase_sample> samples;

    if (options.scope == calibration_scope::per_pixel) {
        std::vector<phase_response> curves;
        curves.reserve(pixels);
        samples.resize(sweep.size());
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                for (std::size_t j = 0; j < sweep.size(); ++j)
                    samples[j] = {sweep[j].measured_phase(x, y), sweep[j].true_phase(x, y)};
                try {
                    curves.push_back(phase_response::fit(samples, options.response));
                } catch (const calibration_error&) {
                    curves.emplace_back();
                }
            }
        return phase_calibration(w, h, std::move(curves), {});
    }

    std::vector<float> offsets(pixels, 0.0f);
    phase_response curve;
    samples.reserve(pixels * sweep.size());
    for (int pass = 0; pass <= std::max(options.iterations, 0); ++pass) {
        samples.clear();
        for (std::size_t j = 0; j < sweep.size(); ++j)
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const float delta =
                        offsets[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                                static_cast<std::size_t>(x)];
                    if (std::isfinite(delta))
                        samples.push_back(
                            {sweep[j].measured_phase(x, y), sweep[j].true_phase(x, y) + delta});
                }
        curve = phase_response::fit(samples, options.response);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                std::size_t n = 0;
                for (std::size_t j = 0; j < sweep.size(); ++j) {
                    const double e =
                        curve.correct(sweep[j].measured_phase(x, y)) - sweep[j].true_phase(x, y);
                    if (!std::isfinite(e)) continue;
                    s += std::sin(e);
                    c += std::cos(e);
                    ++n;
                }
                offsets[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                        static_cast<std::size_t>(x)] =
                    n > 0 ? static_cast<float>(std::atan2(s, c))
                          : std::numeric_limits<float>::quiet_NaN();
            }
    }
    return phase_calibration(w, h, {curve}, std::move(offsets));
}

} // namespace dtof
