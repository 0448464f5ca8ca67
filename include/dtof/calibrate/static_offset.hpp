#pragma once
// Static (harmonic / non-orthogonality) offset of the heterodyne subframe
// (the paper's Sec. 5, "Correcting for Higher-order Harmonics", Fig. 5).
//
// An orthogonal plan reads exactly zero for a static scene. A real rig does
// not: the exposure is not exactly T (model.md: an exposure of T (1 + eps)
// leaks about eps), and harmonics with m l = n k do not integrate away. The
// leak is a fixed function of the pixel's phase for a given rig and timing,
// proportional to the light the pixel receives, so it is calibrated once with
// a static target swept over phase and subtracted from every later frame.
//
// What is tabulated. The static heterodyne reading per unit homodyne
// magnitude, o(phi) = h_static / |M|, |M| = hypot(m_0, m_90), as a function of
// the measured homodyne phase phi = atan2(-m_90, m_0). It is bounded and
// smooth, where the ratio offset r0 = h_static / m it implies has poles at the
// zero crossings of m; the ratio offset is still a function of phi alone,
// because m_0 = |M| cos phi and m_90 = -|M| sin phi by definition of phi:
//     r0(phi) = o(phi) / cos(phi)   (ratio h_0 / m_0),
//     r0(phi) = -o(phi) / sin(phi)  (ratio h_90 / m_90).
// The table is indexed by the raw measured phase (before any phase-response
// correction), so it needs nothing but the three readings of the frame.
//
// Valid for the plan, exposure, subframe timing and generator phase
// synchronisation of the calibration sweep: the leak depends on all of them.
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "../core/view.hpp"
#include "../estimate/ratio.hpp"
#include "periodic_table.hpp"
#include "scope.hpp"

namespace dtof {

/// One pixel's readings of one frame: the heterodyne subframe being calibrated
/// and the homodyne pair (psi = 0, pi/2) that gives the pixel's phase.
struct static_reading {
    double heterodyne = 0.0;
    double homodyne_0 = 0.0;
    double homodyne_90 = 0.0;
};

struct static_offset_options {
    int order = 8;        ///< Fourier harmonics of o(phi)
    int table_size = 128; ///< lookup-table nodes over [0, 2 pi)
};

/// The static offset of one heterodyne subframe, for one pixel or a whole sensor.
class static_offset_curve {
  public:
    /// Uncalibrated: every correction gives NaN.
    static_offset_curve() = default;
    explicit static_offset_curve(periodic_table per_magnitude) : table_(std::move(per_magnitude)) {}

    /// Fits o(phi) to a static sweep, weighting each reading by |M|^2 (the
    /// inverse variance of h / |M| under equal read noise). Readings with a
    /// zero or non-finite homodyne pair are skipped.
    static static_offset_curve fit(std::span<const static_reading> sweep,
                                   const static_offset_options& options = {}) {
        std::vector<double> phases, values, weights;
        phases.reserve(sweep.size());
        values.reserve(sweep.size());
        weights.reserve(sweep.size());
        for (const auto& s : sweep) {
            const double magnitude = std::hypot(s.homodyne_0, s.homodyne_90);
            if (!(magnitude > 0) || !std::isfinite(magnitude) || !std::isfinite(s.heterodyne))
                continue;
            phases.push_back(std::atan2(-s.homodyne_90, s.homodyne_0));
            values.push_back(s.heterodyne / magnitude);
            weights.push_back(magnitude * magnitude);
        }
        try {
            return static_offset_curve(periodic_table(
                fourier_series::fit(phases, values, options.order, weights), options.table_size));
        } catch (const calibration_error& e) {
            throw calibration_error("static offset calibration (" + std::to_string(phases.size()) +
                                    " usable readings of " + std::to_string(sweep.size()) +
                                    "): " + e.what());
        }
    }

    bool empty() const { return table_.empty(); }
    const periodic_table& table() const { return table_; }

    /// o(phi): static heterodyne reading per unit homodyne magnitude.
    double per_magnitude(double phase_rad) const { return table_(phase_rad); }

    /// The static heterodyne reading expected with homodyne pair (m_0, m_90).
    double heterodyne_offset(double m0, double m90) const {
        if (table_.empty()) return std::numeric_limits<double>::quiet_NaN();
        if (m0 == 0.0 && m90 == 0.0) return 0.0; // no light, no leak
        return std::hypot(m0, m90) * table_(std::atan2(-m90, m0));
    }

    /// The heterodyne reading with its static part removed.
    double correct_heterodyne(double h, double m0, double m90) const {
        return h - heterodyne_offset(m0, m90);
    }

    /// r0(phi): the static offset of the ratio h_psi / m_psi at measured phase phi.
    double ratio_offset(double phase_rad, ratio_phase psi = ratio_phase::psi_0) const {
        const double o = table_(phase_rad);
        return psi == ratio_phase::psi_0 ? o / std::cos(phase_rad) : -o / std::sin(phase_rad);
    }

    /// The ratio h_psi / m_psi with its static offset removed, ready for
    /// `velocity_of_ratio`. NaN when the homodyne of that phase is zero.
    double correct_ratio(double r, double m0, double m90,
                         ratio_phase psi = ratio_phase::psi_0) const {
        const double m = psi == ratio_phase::psi_0 ? m0 : m90;
        if (m == 0.0) return std::numeric_limits<double>::quiet_NaN();
        return r - heterodyne_offset(m0, m90) / m;
    }

  private:
    periodic_table table_;
};

/// One frame of a static sweep: the heterodyne subframe and its homodyne pair.
struct static_sweep_frame {
    image_view<const float> heterodyne;
    image_view<const float> homodyne_0;
    image_view<const float> homodyne_90;
};

/// Static offsets of one heterodyne subframe over a sensor: one curve shared by
/// all pixels, or one per pixel.
class static_offset_map {
  public:
    static_offset_map() = default;
    /// `curves` holds one curve (shared) or width * height (row-major).
    static_offset_map(int width, int height, std::vector<static_offset_curve> curves)
        : width_(width), height_(height), curves_(std::move(curves)) {
        const std::size_t pixels = width > 0 && height > 0 ? static_cast<std::size_t>(width) *
                                                                 static_cast<std::size_t>(height)
                                                           : 0;
        if (pixels == 0 || (curves_.size() != 1 && curves_.size() != pixels))
            throw calibration_error("static_offset_map: " + std::to_string(curves_.size()) +
                                    " curves for a " + std::to_string(width) + " x " +
                                    std::to_string(height) + " sensor; expected 1 or " +
                                    std::to_string(pixels));
    }

    int width() const { return width_; }
    int height() const { return height_; }
    bool shared() const { return curves_.size() == 1; }
    /// Pixels the sweep could not calibrate (their corrections are NaN).
    std::size_t uncalibrated_pixels() const {
        std::size_t n = 0;
        for (const auto& c : curves_)
            n += c.empty() ? 1 : 0;
        return shared() && n == 1 ? pixel_count() : n;
    }
    std::size_t pixel_count() const {
        return static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    }
    const static_offset_curve& at(int x, int y) const {
        return shared() ? curves_.front()
                        : curves_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                                  static_cast<std::size_t>(x)];
    }

    /// The heterodyne image with every pixel's static part removed. Pixels
    /// without a calibration come out NaN.
    image_buffer<float> correct_heterodyne(image_view<const float> h, image_view<const float> m0,
                                           image_view<const float> m90) const {
        require_size(h, width_, height_, "static_offset_map::correct_heterodyne: heterodyne");
        require_size(m0, width_, height_, "static_offset_map::correct_heterodyne: homodyne_0");
        require_size(m90, width_, height_, "static_offset_map::correct_heterodyne: homodyne_90");
        image_buffer<float> out(width_, height_);
        for (int y = 0; y < height_; ++y)
            for (int x = 0; x < width_; ++x)
                out(x, y) =
                    static_cast<float>(at(x, y).correct_heterodyne(h(x, y), m0(x, y), m90(x, y)));
        return out;
    }

  private:
    int width_ = 0, height_ = 0;
    std::vector<static_offset_curve> curves_;
};

/// Fits the static offsets of one heterodyne subframe from a static sweep
/// (a static target, the generator's illumination phase stepped over a turn).
/// Shared: one curve from the readings of every pixel. Per pixel: a pixel whose
/// sweep cannot be fitted (dead, saturated, too few valid frames) is left
/// uncalibrated (NaN corrections) rather than failing the whole sensor.
inline static_offset_map fit_static_offsets(std::span<const static_sweep_frame> sweep,
                                            calibration_scope scope = calibration_scope::per_pixel,
                                            const static_offset_options& options = {}) {
    if (sweep.empty()) throw calibration_error("fit_static_offsets: the sweep has no frames");
    const int w = sweep.front().heterodyne.width, h = sweep.front().heterodyne.height;
    for (std::size_t j = 0; j < sweep.size(); ++j) {
        const std::string frame = "fit_static_offsets: frame " + std::to_string(j);
        require_size(sweep[j].heterodyne, w, h, frame + " heterodyne");
        require_size(sweep[j].homodyne_0, w, h, frame + " homodyne_0");
        require_size(sweep[j].homodyne_90, w, h, frame + " homodyne_90");
    }
    if (w <= 0 || h <= 0) throw calibration_error("fit_static_offsets: the frames are empty");
    auto reading = [&](std::size_t j, int x, int y) {
        return static_reading{sweep[j].heterodyne(x, y), sweep[j].homodyne_0(x, y),
                              sweep[j].homodyne_90(x, y)};
    };
    if (scope == calibration_scope::shared) {
        std::vector<static_reading> all;
        all.reserve(sweep.size() * static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
        for (std::size_t j = 0; j < sweep.size(); ++j)
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    all.push_back(reading(j, x, y));
        return static_offset_map(w, h, {static_offset_curve::fit(all, options)});
    }
    std::vector<static_offset_curve> curves;
    curves.reserve(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    std::vector<static_reading> pixel(sweep.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            for (std::size_t j = 0; j < sweep.size(); ++j)
                pixel[j] = reading(j, x, y);
            try {
                curves.push_back(static_offset_curve::fit(pixel, options));
            } catch (const calibration_error&) {
                curves.emplace_back(); // this pixel stays uncalibrated
            }
        }
    return static_offset_map(w, h, std::move(curves));
}

} // namespace dtof
