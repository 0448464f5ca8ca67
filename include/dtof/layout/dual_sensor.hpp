#pragma once
// Dual-sensor layout: two co-axial sensors expose at the same time; each
// subframe is a whole plane of sensor 0 or sensor 1. meta.registration maps
// sensor-1 pixel coordinates to sensor-0 pixel coordinates (an affine 2x3
// map), so a sensor-1 plane is resampled onto the sensor-0 grid through its
// inverse, bilinearly. Sensor-0 pixels whose preimage falls outside the
// sensor-1 frame (or touches a non-finite sample) are invalid.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "../core/sample.hpp"
#include "arrangement.hpp"
#include "checks.hpp"
#include "concept.hpp"

namespace dtof {

/// The inverse of an affine map, or throws layout_error if it is singular or not finite.
inline affine2 inverse(const affine2& a) {
    const auto& m = a.m;
    for (double v : m)
        if (!std::isfinite(v))
            throw layout_error("registration: the affine map has a non-finite entry");
    const double det = m[0] * m[4] - m[1] * m[3];
    const double scale = std::fabs(m[0] * m[4]) + std::fabs(m[1] * m[3]);
    if (det == 0.0 || std::fabs(det) <= 1e-12 * scale)
        throw layout_error("registration: the affine map is singular (determinant " +
                           std::to_string(det) +
                           "); it must map sensor-1 pixels one-to-one onto sensor-0 pixels");
    const double i0 = m[4] / det, i1 = -m[1] / det, i3 = -m[3] / det, i4 = m[0] / det;
    return affine2{{i0, i1, -(i0 * m[2] + i1 * m[5]), i3, i4, -(i3 * m[2] + i4 * m[5])}};
}

namespace detail {

/// std::floor(v) for |v| < 2^52 by a conversion (no call, same value); std::floor beyond.
inline double floor_of(double v) {
    if (!(std::fabs(v) < 4503599627370496.0)) return std::floor(v);
    const double t = static_cast<double>(static_cast<long long>(v));
    return t > v ? t - 1.0 : t;
}

/// One output pixel of the sensor-1 resampling: sample_bilinear(in, u, v,
/// sample_border::centres) (core/sample.hpp) written out, and the noise scale's weights
/// u - floor(u), v - floor(v).
struct resampled {
    float value;
    bool ok;
    double wx, wy;
};
inline resampled resample_at(image_view<const float> in, double u, double v) {
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    constexpr double margin = 1e-9, largest = std::numeric_limits<float>::max();
    const double right = in.width - 1.0, bottom = in.height - 1.0;
    if (!(u >= -margin && v >= -margin && u <= right + margin && v <= bottom + margin))
        return {nan, false, 0.0, 0.0};
    const double cu = u < 0.0 ? 0.0 : (u > right ? right : u);
    const double cv = v < 0.0 ? 0.0 : (v > bottom ? bottom : v);
    const int x0 = static_cast<int>(cu), y0 = static_cast<int>(cv);
    const double fx = cu - x0, fy = cv - y0;
    const int x1 = fx > 0.0 ? x0 + 1 : x0, y1 = fy > 0.0 ? y0 + 1 : y0;
    const float* r0 = in.row(y0);
    const float* r1 = in.row(y1);
    const double v00 = r0[x0], v10 = r0[x1], v01 = r1[x0], v11 = r1[x1];
    const double top = fx > 0.0 ? (1.0 - fx) * v00 + fx * v10 : v00;
    const double low = fx > 0.0 ? (1.0 - fx) * v01 + fx * v11 : v01;
    const double value = fy > 0.0 ? (1.0 - fy) * top + fy * low : top;
    if (!(std::fabs(value) <= largest)) return {nan, false, 0.0, 0.0};
    return {static_cast<float>(value), true, u - floor_of(u), v - floor_of(v)};
}

} // namespace detail

struct dual_sensor {
    static constexpr std::string_view name = "dual_sensor";

    int subframe_at(const capture_meta& m, int plane, int /*x*/, int /*y*/) const {
        return layout_checks::subframe_of_plane(m, plane);
    }

    /// Sensor-1 samples look at registration(x, y) on the sensor-0 grid.
    std::array<double, 2> scene_position(const capture_meta& m, int subframe, int x, int y) const {
        layout_checks::subframe_index(name, m, subframe);
        if (m.subframes[static_cast<std::size_t>(subframe)].sensor == 1) {
            if (!m.registration)
                throw layout_error(layout_checks::prefix(name) + "subframe " +
                                   std::to_string(subframe) +
                                   " is on sensor 1 but the capture has no \"registration\"");
            return m.registration->apply(x, y);
        }
        return {static_cast<double>(x), static_cast<double>(y)};
    }

    void validate(const capture_meta& m, int plane_count) const {
        layout_checks::frame_and_planes(name, m, plane_count);
        layout_checks::one_plane_per_subframe(name, m, true);
        bool any_sensor1 = false;
        for (const auto& s : m.subframes)
            any_sensor1 = any_sensor1 || s.sensor == 1;
        if (any_sensor1 && !m.registration)
            throw layout_error(layout_checks::prefix(name) +
                               "a subframe is on sensor 1 but the capture has no \"registration\" "
                               "(the 2x3 affine map from sensor-1 to sensor-0 pixel coordinates)");
        if (m.registration) (void)inverse(*m.registration);
        layout_checks::no_parameters(name, m);
    }

    /// Subframe j on plane j; even j on sensor 0, odd j on sensor 1; the pair
    /// (2i, 2i + 1) exposed together in slot i, each sensor from its own input.
    arrangement arrange(int n) const {
        arrangement a;
        for (int j = 0; j < n; ++j)
            a.subframes.push_back({.plane = j, .sensor = j % 2, .slot = j / 2, .input = j % 2});
        return a;
    }

    /// Sensor-0 planes are read as they stand.
    int identity_plane(const capture_meta& m, int subframe) const {
        layout_checks::subframe_index(name, m, subframe);
        const auto& s = m.subframes[static_cast<std::size_t>(subframe)];
        return s.sensor == 0 ? s.plane : -1;
    }

    /// Sensor 0: the sample's own flag; sensor 1: any flag of the 2 x 2
    /// samples the bilinear resampling reads.
    void demultiplex_mask(const capture_meta& m, const plane_stack<std::uint8_t>& masks,
                          int subframe, image_view<std::uint8_t> out) const {
        layout_checks::mask_shape(name, m, masks, subframe, out);
        const auto& s = m.subframes[static_cast<std::size_t>(subframe)];
        const auto in = masks.view(s.plane);
        if (s.sensor == 0 || !m.registration) {
            for (int y = 0; y < m.height; ++y) {
                const std::uint8_t* __restrict from = in.row(y);
                std::uint8_t* __restrict to = out.row(y);
                for (int x = 0, w = m.width; x < w; ++x)
                    to[x] = from[x] ? 1 : 0;
            }
            return;
        }
        const affine2 to_sensor1 = inverse(*m.registration);
        for (int y = 0; y < m.height; ++y) {
            std::uint8_t* o = out.row(y);
            for (int x = 0; x < m.width; ++x) {
                const auto [u, v] = to_sensor1.apply(x, y);
                std::uint8_t flag = 0;
                if (std::isfinite(u) && std::isfinite(v)) {
                    const double fu = detail::floor_of(u), fv = detail::floor_of(v);
                    // the samples (fu + 0/1, fv + 0/1) inside the frame, in integers
                    if (fu >= -1 && fu < m.width && fv >= -1 && fv < m.height) {
                        const int ix = static_cast<int>(fu), iy = static_cast<int>(fv);
                        const bool left = ix >= 0, right = ix + 1 < m.width;
                        if (iy >= 0) {
                            const std::uint8_t* r = in.row(iy);
                            flag |= (left && r[ix]) || (right && r[ix + 1]) ? 1 : 0;
                        }
                        if (iy + 1 < m.height) {
                            const std::uint8_t* r = in.row(iy + 1);
                            flag |= (left && r[ix]) || (right && r[ix + 1]) ? 1 : 0;
                        }
                    }
                }
                o[x] = flag;
            }
        }
    }

    void demultiplex(const capture_meta& m, const raw_planes& raw, int subframe,
                     image_view<float> out, image_view<std::uint8_t> valid) const {
        demultiplex(m, raw, subframe, out, valid, image_view<float>{});
    }

    /// The same, and the noise variance of each output value relative to one
    /// raw sample's (1 on sensor 0; the bilinear weights' sum of squares on
    /// sensor 1), if `noise_scale` has pixels.
    void demultiplex(const capture_meta& m, const raw_planes& raw, int subframe,
                     image_view<float> out, image_view<std::uint8_t> valid,
                     image_view<float> noise_scale) const {
        const bool scale_wanted = noise_scale.data != nullptr;
        const auto& s = layout_checks::demultiplex_checks(*this, m, raw, subframe, out, valid);
        const auto in = layout_checks::plane_view(raw, s.plane);
        constexpr float nan = std::numeric_limits<float>::quiet_NaN();
        if (s.sensor == 0) {
            for (int y = 0; y < m.height; ++y)
                for (int x = 0; x < m.width; ++x) {
                    const bool ok = std::isfinite(in(x, y));
                    out(x, y) = ok ? in(x, y) : nan;
                    valid(x, y) = ok ? 1 : 0;
                    if (scale_wanted) noise_scale(x, y) = ok ? 1.0f : nan;
                }
            return;
        }
        const affine2 to_sensor1 = inverse(*m.registration);
        for (int y = 0; y < m.height; ++y) {
            float* o = out.row(y);
            std::uint8_t* ok_row = valid.row(y);
            float* scale_row = scale_wanted ? noise_scale.row(y) : nullptr;
            for (int x = 0; x < m.width; ++x) {
                const auto [u, v] = to_sensor1.apply(x, y);
                const detail::resampled r = detail::resample_at(in, u, v);
                o[x] = r.value;
                ok_row[x] = r.ok ? 1 : 0;
                if (!scale_row) continue;
                // the weights (1 - fx, fx) x (1 - fy, fy) of sample_bilinear()
                const double sx = (1 - r.wx) * (1 - r.wx) + r.wx * r.wx;
                const double sy = (1 - r.wy) * (1 - r.wy) + r.wy * r.wy;
                scale_row[x] = r.ok ? static_cast<float>(sx * sy) : nan;
            }
        }
    }
};

static_assert(sensor_layout<dual_sensor>);

} // namespace dtof
