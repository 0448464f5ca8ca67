#pragma once
// A reconstruction against a ground truth (the simulator's, or a measured
// reference): error statistics over the pixels valid in both, and the spread
// of (estimate - truth) / sigma, which says whether the sigma maps are honest.
// Two sets of pixels, never pooled: the steady ones (one surface through the
// whole capture: what the estimators model) and the unsteady ones (an edge
// crosses them between subframes; their error is that of the motion, not of
// the estimator).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "../core/maps.hpp"
#include "reconstruction.hpp"

namespace dtof {

/// The truth a reconstruction is compared with: velocity [m/s], depth [m] at
/// reference_time_s; NaN where no surface is hit; an empty map is absent
/// (amplitude is not compared); the unsteady pixels. Kept as a name for
/// scene_truth.
using truth_maps = scene_truth;

struct error_stats {
    std::size_t count = 0;
    double median_abs = 0.0, rmse = 0.0, p95_abs = 0.0, median = 0.0, max_abs = 0.0;
    /// Over the same pixels: the median predicted 1-sigma and the standard
    /// deviation of the z-score (estimate - truth) / sigma (1 when the sigma
    /// maps are right; NaN without sigma maps).
    double median_sigma = std::numeric_limits<double>::quiet_NaN();
    double z_std = std::numeric_limits<double>::quiet_NaN();
    double beyond_4_sigma = std::numeric_limits<double>::quiet_NaN(); ///< fraction with |z| > 4
};

/// The errors over one set of pixels.
struct pixel_set_errors {
    error_stats velocity, depth;
    std::size_t truth_pixels = 0; ///< pixels of the set (the truth has a surface there)
    std::size_t valid_pixels = 0; ///< of those, valid in the result
    double valid_fraction() const {
        return truth_pixels ? static_cast<double>(valid_pixels) / static_cast<double>(truth_pixels)
                            : 0.0;
    }
};

/// The errors over the steady pixels of one object of the scene, and the
/// median velocity there, true and estimated (over the valid ones).
struct object_errors : pixel_set_errors {
    std::string name;
    double truth_median_velocity_mps = std::numeric_limits<double>::quiet_NaN();
    double estimate_median_velocity_mps = std::numeric_limits<double>::quiet_NaN();
};

/// The errors over the steady pixels (the members inherited: where the truth
/// has one surface throughout the capture), apart over the unsteady ones
/// (`unsteady`; no pixels when the truth does not mark any), and over the
/// steady pixels of each object the truth names (`objects`, in its order,
/// those with at least one pixel).
struct truth_comparison : pixel_set_errors {
    pixel_set_errors unsteady;
    std::vector<object_errors> objects;
};

/// Statistics of errors e (and their sigmas, same length or empty).
inline error_stats stats_of(std::vector<double> e, const std::vector<double>& sigma = {}) {
    error_stats s;
    s.count = e.size();
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    if (e.empty()) {
        s.median_abs = s.rmse = s.p95_abs = s.median = s.max_abs = nan;
        return s;
    }
    auto median_of_sorted = [](const std::vector<double>& v) {
        const std::size_t n = v.size();
        return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    };
    if (sigma.size() == e.size()) {
        std::vector<double> sg;
        double zz = 0;
        std::size_t nz = 0, far = 0;
        for (std::size_t i = 0; i < e.size(); ++i) {
            if (!(sigma[i] > 0) || !std::isfinite(sigma[i])) continue;
            sg.push_back(sigma[i]);
            const double z = e[i] / sigma[i];
            zz += z * z;
            ++nz;
            if (std::fabs(z) > 4) ++far;
        }
        if (nz > 0) {
            std::sort(sg.begin(), sg.end());
            s.median_sigma = median_of_sorted(sg);
            s.z_std = std::sqrt(zz / static_cast<double>(nz));
            s.beyond_4_sigma = static_cast<double>(far) / static_cast<double>(nz);
        }
    }
    double sq = 0;
    for (double v : e)
        sq += v * v;
    s.rmse = std::sqrt(sq / static_cast<double>(e.size()));
    std::vector<double> sorted = e;
    std::sort(sorted.begin(), sorted.end());
    s.median = median_of_sorted(sorted);
    for (double& v : e)
        v = std::fabs(v);
    std::sort(e.begin(), e.end());
    s.median_abs = median_of_sorted(e);
    const std::size_t rank =
        static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(e.size())));
    s.p95_abs = e[std::max<std::size_t>(rank, 1) - 1]; // nearest-rank percentile
    s.max_abs = e.back();
    return s;
}

/// `velocity` defaults to r.velocity_mps; pass r.raw_velocity_mps for the
/// estimate before denoising. The sigma columns are filled for whichever of
/// the two the sigma maps describe (r.sigma_describes_denoised). A truth
/// without unsteady pixels
/// (velocity_depth_maps) counts every pixel as steady.
inline truth_comparison compare(const reconstruction& r, const scene_truth& truth,
                                const image_buffer<float>* velocity = nullptr) {
    if (truth.width() != r.width() || truth.height() != r.height())
        throw domain_error("the truth is " + std::to_string(truth.width()) + " x " +
                           std::to_string(truth.height()) + " but the reconstruction is " +
                           std::to_string(r.width()) + " x " + std::to_string(r.height()));
    for (const auto* m : {&truth.velocity_mps, &truth.depth_m})
        if (!m->empty() && !m->same_size(r.width(), r.height()))
            throw domain_error("the truth maps differ in size: " + std::to_string(m->width) +
                               " x " + std::to_string(m->height) + " against " +
                               std::to_string(r.width()) + " x " + std::to_string(r.height()));
    if (!truth.unsteady.empty() && !truth.unsteady.same_size(r.width(), r.height()))
        throw domain_error("the truth's unsteady-pixel map is " +
                           std::to_string(truth.unsteady.width) + " x " +
                           std::to_string(truth.unsteady.height) + " against " +
                           std::to_string(r.width()) + " x " + std::to_string(r.height()));
    const image_buffer<float>& v = velocity && !velocity->empty() ? *velocity : r.velocity_mps;
    // The sigma maps describe the final map, or the raw one (before a
    // denoiser that gives no sigma): judge only the map they describe.
    const bool raw_given = &v != &r.velocity_mps;
    const bool sigma_valid = !r.denoising.applied ||
                             (raw_given ? !r.sigma_describes_denoised : r.sigma_describes_denoised);
    struct samples {
        std::vector<double> ev, ed, sv, sd;
    } set[2];
    truth_comparison c;
    pixel_set_errors* out[2] = {&c, &c.unsteady};
    const float* tv = truth.velocity_mps.empty() ? nullptr : truth.velocity_mps.data();
    const float* td = truth.depth_m.empty() ? nullptr : truth.depth_m.data();
    for (std::size_t i = 0; i < r.pixels(); ++i) {
        const bool has_v = tv && std::isfinite(tv[i]);
        const bool has_d = td && std::isfinite(td[i]);
        if (!has_v && !has_d) continue;
        const int k = truth.is_unsteady(i) ? 1 : 0;
        ++out[k]->truth_pixels;
        if (r.reason.pixels[i] != pixel_reason::ok) continue;
        ++out[k]->valid_pixels;
        if (has_v) {
            set[k].ev.push_back(static_cast<double>(v.pixels[i]) - tv[i]);
            set[k].sv.push_back(r.velocity_sigma_mps.empty() ? 0.0
                                                             : r.velocity_sigma_mps.pixels[i]);
        }
        if (has_d) {
            set[k].ed.push_back(static_cast<double>(r.depth_m.pixels[i]) - td[i]);
            set[k].sd.push_back(r.depth_sigma_m.empty() ? 0.0 : r.depth_sigma_m.pixels[i]);
        }
    }
    for (int k = 0; k < 2; ++k) {
        out[k]->velocity =
            stats_of(std::move(set[k].ev), sigma_valid ? set[k].sv : std::vector<double>{});
        out[k]->depth = stats_of(std::move(set[k].ed), set[k].sd);
    }
    if (!truth.object.empty() && !truth.object.same_size(r.width(), r.height()))
        throw domain_error("the truth's object map is " + std::to_string(truth.object.width) +
                           " x " + std::to_string(truth.object.height) + " against " +
                           std::to_string(r.width()) + " x " + std::to_string(r.height()));
    for (std::size_t k = 1; !truth.object.empty() && k <= truth.objects.size(); ++k) {
        samples o;
        std::vector<double> tv_set, ev_set;
        object_errors e;
        e.name = truth.objects[k - 1];
        for (std::size_t i = 0; i < r.pixels(); ++i) {
            if (truth.object.pixels[i] != k || truth.is_unsteady(i)) continue;
            const bool has_v = tv && std::isfinite(tv[i]);
            const bool has_d = td && std::isfinite(td[i]);
            if (!has_v && !has_d) continue;
            ++e.truth_pixels;
            if (r.reason.pixels[i] != pixel_reason::ok) continue;
            ++e.valid_pixels;
            if (has_v) {
                o.ev.push_back(static_cast<double>(v.pixels[i]) - tv[i]);
                o.sv.push_back(r.velocity_sigma_mps.empty() ? 0.0 : r.velocity_sigma_mps.pixels[i]);
                tv_set.push_back(tv[i]);
                ev_set.push_back(v.pixels[i]);
            }
            if (has_d) {
                o.ed.push_back(static_cast<double>(r.depth_m.pixels[i]) - td[i]);
                o.sd.push_back(r.depth_sigma_m.empty() ? 0.0 : r.depth_sigma_m.pixels[i]);
            }
        }
        if (e.truth_pixels == 0) continue;
        e.velocity = stats_of(std::move(o.ev), sigma_valid ? o.sv : std::vector<double>{});
        e.depth = stats_of(std::move(o.ed), o.sd);
        e.truth_median_velocity_mps = stats_of(std::move(tv_set)).median;
        e.estimate_median_velocity_mps = stats_of(std::move(ev_set)).median;
        c.objects.push_back(std::move(e));
    }
    return c;
}

/// The same against maps without unsteady pixels (every pixel steady).
inline truth_comparison compare(const reconstruction& r, const velocity_depth_maps& truth,
                                const image_buffer<float>* velocity = nullptr) {
    scene_truth t;
    static_cast<velocity_depth_maps&>(t) = truth;
    return compare(r, t, velocity);
}

} // namespace dtof
