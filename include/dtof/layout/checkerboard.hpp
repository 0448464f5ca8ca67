#pragma once
// Checkerboard layout: two subframes share one plane and one exposure; the
// "even" subframe is measured where (x + y) % 2 == 0 (x the column, y the
// row), the "odd" one on the other pixels. Recovering a full-resolution image
// of one subframe needs its samples at the pixels that carry the other.
//
// interpolate (default): each missing sample is a weighted mean of its four
// measured neighbours, guided by the other subframe of the same plane, which
// IS measured at the missing pixel p. For a neighbour q the guide there is
// estimated from the guide samples around q (the mean of its complete
// left/right and up/down pairs, exact on a linear guide); the weight falls with
// the difference d_q = g(p) - g^(q) as 1 / (1 + (d_q / (edge_threshold * s))^2),
// s the local guide magnitude. Neighbours across a step of the guide get
// almost no weight, so edges stay sharp; on a linear guide opposite
// neighbours get equal weights, so a linear field is reproduced exactly.
//
// half_resolution: no arithmetic at all. Pixels 2X and 2X + 1 of a row form a
// cell holding one sample of each subframe; both pixels of the cell receive
// the cell's raw sample of the subframe. Every output value is a raw sample,
// the horizontal resolution is halved, and the full-grid contract of
// demultiplex is kept (so subframes can be combined pixel by pixel). The last
// column of an odd-width frame is invalid for the subframe it does not carry.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "arrangement.hpp"
#include "checks.hpp"
#include "concept.hpp"

namespace dtof {

enum class checkerboard_mode { interpolate, half_resolution };

struct checkerboard {
    static constexpr std::string_view name = "checkerboard";

    checkerboard_mode mode = checkerboard_mode::interpolate;
    /// Relative guide difference at which a neighbour's weight halves.
    double edge_threshold = 0.05;

    static constexpr int parity_of(pixel_set p) { return p == pixel_set::odd ? 1 : 0; }

    int subframe_at(const capture_meta& m, int plane, int x, int y) const {
        const int parity = (x + y) % 2;
        for (std::size_t j = 0; j < m.subframes.size(); ++j) {
            const auto& s = m.subframes[j];
            if (s.plane == plane && (s.pixels == pixel_set::all || parity_of(s.pixels) == parity))
                return static_cast<int>(j);
        }
        return -1;
    }

    std::array<double, 2> scene_position(const capture_meta&, int, int x, int y) const {
        return {static_cast<double>(x), static_cast<double>(y)};
    }

    void validate(const capture_meta& m, int plane_count) const {
        layout_checks::frame_and_planes(name, m, plane_count);
        const auto pre = layout_checks::prefix(name);
        if (!(edge_threshold > 0.0) || !std::isfinite(edge_threshold))
            throw layout_error(pre + "edge_threshold " + std::to_string(edge_threshold) +
                               " must be a positive, finite number");
        std::unordered_map<long long, std::size_t> first;
        for (std::size_t j = 0; j < m.subframes.size(); ++j) {
            const auto& s = m.subframes[j];
            if (s.pixels == pixel_set::all)
                throw layout_error(
                    pre + "subframe " + std::to_string(j) +
                    " has no \"pixels\": \"even\" or \"odd\" (it says \"all\"); every "
                    "checkerboard subframe names the half of its plane it is measured on");
            if (s.sensor != 0)
                throw layout_error(pre + "subframe " + std::to_string(j) +
                                   " has \"sensor\": " + std::to_string(s.sensor) +
                                   "; only the dual_sensor layout has a sensor 1");
            auto [it, fresh] =
                first.try_emplace(2 * static_cast<long long>(s.plane) + parity_of(s.pixels), j);
            if (!fresh)
                throw layout_error(pre + "subframes " + std::to_string(it->second) + " and " +
                                   std::to_string(j) + " both claim the " +
                                   layout_checks::pixels_name(s.pixels) + " pixels of plane " +
                                   std::to_string(s.plane));
        }
        layout_checks::no_parameters(name, m);
    }

    /// Subframes 2i and 2i + 1 share plane i and slot i: the even pixels from
    /// sensor input 0, the odd ones from input 1. An odd count leaves the odd
    /// pixels of the last plane unmeasured.
    arrangement arrange(int n) const {
        arrangement a;
        for (int j = 0; j < n; ++j)
            a.subframes.push_back({.plane = j / 2,
                                   .pixels = j % 2 == 0 ? pixel_set::even : pixel_set::odd,
                                   .slot = j / 2,
                                   .input = j % 2});
        return a;
    }

    /// A measured pixel's own flag; an interpolated one is flagged if any of
    /// its four neighbours carrying the subframe is (half_resolution: the
    /// cell's sample).
    void demultiplex_mask(const capture_meta& m, const plane_stack<std::uint8_t>& masks,
                          int subframe, image_view<std::uint8_t> out) const {
        layout_checks::mask_shape(name, m, masks, subframe, out);
        const auto& s = m.subframes[static_cast<std::size_t>(subframe)];
        const auto in = masks.view(s.plane);
        const int parity = parity_of(s.pixels), w = m.width, h = m.height;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                if (mode == checkerboard_mode::half_resolution) {
                    const int cell = x - x % 2;
                    const int xs = ((cell + y) % 2 == parity) ? cell : cell + 1;
                    out(x, y) = xs < w && in(xs, y) ? 1 : 0;
                } else if ((x + y) % 2 == parity) {
                    out(x, y) = in(x, y) ? 1 : 0;
                } else {
                    const bool f = (x > 0 && in(x - 1, y)) || (x + 1 < w && in(x + 1, y)) ||
                                   (y > 0 && in(x, y - 1)) || (y + 1 < h && in(x, y + 1));
                    out(x, y) = f ? 1 : 0;
                }
            }
    }

    void demultiplex(const capture_meta& m, const raw_planes& raw, int subframe,
                     image_view<float> out, image_view<std::uint8_t> valid) const {
        demultiplex(m, raw, subframe, out, valid, image_view<float>{});
    }

    /// The same, and the noise variance of each output value relative to one
    /// raw sample's (1 where measured, sum(w^2) / sum(w)^2 where interpolated;
    /// the samples' own variances taken equal), if `noise_scale` has pixels.
    void demultiplex(const capture_meta& m, const raw_planes& raw, int subframe,
                     image_view<float> out, image_view<std::uint8_t> valid,
                     image_view<float> noise_scale) const {
        const auto& s = layout_checks::demultiplex_checks(*this, m, raw, subframe, out, valid);
        const auto in = layout_checks::plane_view(raw, s.plane);
        const int parity = parity_of(s.pixels);
        if (mode == checkerboard_mode::half_resolution) {
            half_resolution(in, parity, out, valid);
            if (noise_scale.data)
                for (int y = 0; y < in.height; ++y)
                    for (int x = 0; x < in.width; ++x)
                        noise_scale(x, y) = valid(x, y) ? 1.0f : nan;
        } else {
            interpolate(in, parity, out, valid, noise_scale);
        }
    }

  private:
    static constexpr float nan = std::numeric_limits<float>::quiet_NaN();

    static void half_resolution(image_view<const float> in, int parity, image_view<float> out,
                                image_view<std::uint8_t> valid) {
        for (int y = 0; y < in.height; ++y)
            for (int x = 0; x < in.width; ++x) {
                const int cell = x - x % 2;
                const int xs = ((cell + y) % 2 == parity) ? cell : cell + 1;
                const bool ok = xs < in.width && std::isfinite(in(xs, y));
                out(x, y) = ok ? in(xs, y) : nan;
                valid(x, y) = ok ? 1 : 0;
            }
    }

    void interpolate(image_view<const float> in, int parity, image_view<float> out,
                     image_view<std::uint8_t> valid, image_view<float> noise_scale) const {
        const bool scale_wanted = noise_scale.data != nullptr;
        const int w = in.width, h = in.height;
        static constexpr int dx[4] = {-1, 1, 0, 0};
        static constexpr int dy[4] = {0, 0, -1, 1};
        auto inside = [&](int x, int y) { return x >= 0 && y >= 0 && x < w && y < h; };
        auto finite_at = [&](int x, int y) { return inside(x, y) && std::isfinite(in(x, y)); };
        // rows whose samples are all finite: a pixel two or more away from the border with
        // such rows around it takes the same arithmetic without the tests (interior())
        std::vector<std::uint8_t> finite_row(static_cast<std::size_t>(h));
        for (int y = 0; y < h; ++y) {
            const float* r = in.row(y);
            bool all = true;
            for (int x = 0; x < w; ++x)
                all &= std::isfinite(r[x]);
            finite_row[static_cast<std::size_t>(y)] = all ? 1 : 0;
        }
        for (int y = 0; y < h; ++y) {
            bool rows_finite = y >= 2 && y + 2 < h;
            for (int k = -2; rows_finite && k <= 2; ++k)
                rows_finite = finite_row[static_cast<std::size_t>(y + k)] != 0;
            if (rows_finite) {
                const float* rows[5] = {in.row(y - 2), in.row(y - 1), in.row(y), in.row(y + 1),
                                        in.row(y + 2)};
                float* o = out.row(y);
                std::uint8_t* ok = valid.row(y);
                float* sc = scale_wanted ? noise_scale.row(y) : nullptr;
                // the measured pixels of the row, then the interpolated ones inside
                for (int x = (parity - y % 2 + 2) % 2; x < w; x += 2) {
                    o[x] = rows[2][x];
                    ok[x] = 1;
                    if (sc) sc[x] = 1.0f;
                }
                for (int x = (parity - y % 2 + 3) % 2; x < w; x += 2) {
                    if (x < 2 || x + 2 >= w) continue;
                    const auto [value, scale] = interior(rows, x);
                    o[x] = value;
                    ok[x] = 1;
                    if (sc) sc[x] = scale;
                }
            }
            for (int x = 0; x < w; ++x) {
                if (rows_finite && x >= 2 && x + 2 < w) {
                    x = w - 3; // the interior is done
                    continue;
                }
                if ((x + y) % 2 == parity) {
                    const bool ok = std::isfinite(in(x, y));
                    out(x, y) = ok ? in(x, y) : nan;
                    valid(x, y) = ok ? 1 : 0;
                    if (scale_wanted) noise_scale(x, y) = ok ? 1.0f : nan;
                    continue;
                }
                // (x, y) carries the guide; its four neighbours carry the subframe.
                const bool guided = std::isfinite(in(x, y));
                const double g = guided ? in(x, y) : 0.0;
                double value[4] = {0, 0, 0, 0}, guide_diff[4] = {0, 0, 0, 0};
                double guide_mag = std::fabs(g);
                bool use[4] = {false, false, false, false};
                int n = 0, n_guide = guided ? 1 : 0;
                for (int k = 0; k < 4; ++k) {
                    const int qx = x + dx[k], qy = y + dy[k];
                    use[k] = finite_at(qx, qy);
                    if (!use[k]) continue;
                    ++n;
                    value[k] = in(qx, qy);
                    // Guide at q: the mean of the complete opposite pairs around q (exact on a
                    // linear guide, also on the border), else of whatever guide samples q has.
                    double pair_sum = 0.0, any_sum = 0.0;
                    int pairs = 0, count = 0;
                    for (int i = 0; i < 4; i += 2) {
                        const bool a = finite_at(qx + dx[i], qy + dy[i]);
                        const bool b = finite_at(qx + dx[i + 1], qy + dy[i + 1]);
                        const double va = a ? in(qx + dx[i], qy + dy[i]) : 0.0;
                        const double vb = b ? in(qx + dx[i + 1], qy + dy[i + 1]) : 0.0;
                        if (a && b) {
                            pair_sum += 0.5 * (va + vb);
                            ++pairs;
                        }
                        any_sum += va + vb;
                        count += int(a) + int(b);
                    }
                    const double g_q =
                        pairs > 0 ? pair_sum / pairs : (count > 0 ? any_sum / count : g);
                    guide_diff[k] = guided ? g - g_q : 0.0;
                    if (count > 0) {
                        guide_mag += std::fabs(g_q);
                        ++n_guide;
                    }
                }
                if (n == 0) {
                    out(x, y) = nan;
                    valid(x, y) = 0;
                    if (scale_wanted) noise_scale(x, y) = nan;
                    continue;
                }
                // Cauchy weights on the guide difference, relative to the local guide level;
                // the tiny floor keeps an all-zero guide (no signal) an unweighted mean.
                const double scale =
                    edge_threshold * (n_guide > 0 ? guide_mag / n_guide : 0.0) + 1e-30;
                double wsum = 0.0, vsum = 0.0, plain = 0.0, w2sum = 0.0;
                for (int k = 0; k < 4; ++k) {
                    if (!use[k]) continue;
                    const double t = guide_diff[k] / scale;
                    const double wk = 1.0 / (1.0 + t * t);
                    wsum += wk;
                    w2sum += wk * wk;
                    vsum += wk * value[k];
                    plain += value[k];
                }
                out(x, y) = static_cast<float>(wsum > 0.0 ? vsum / wsum : plain / n);
                valid(x, y) = 1;
                if (scale_wanted)
                    noise_scale(x, y) =
                        static_cast<float>(wsum > 0.0 ? w2sum / (wsum * wsum) : 1.0 / n);
            }
        }
    }

    /// interpolate() at a pixel two or more away from the border, rows[0..4] the rows
    /// y - 2 .. y + 2 with every sample finite: the same operations in the same order,
    /// without the tests. Returns the value and its noise scale.
    std::array<float, 2> interior(const float* const* rows, int x) const {
        const float* r0 = rows[0];
        const float* r1 = rows[1];
        const float* r2 = rows[2];
        const float* r3 = rows[3];
        const float* r4 = rows[4];
        const double g = r2[x];
        // the four neighbours (left, right, up, down) and the guide at each: the mean of
        // its left/right and up/down pairs
        const double value[4] = {r2[x - 1], r2[x + 1], r1[x], r3[x]};
        auto guide_at = [](double a, double b, double c, double d) {
            return (0.0 + 0.5 * (a + b) + 0.5 * (c + d)) / 2;
        };
        const double g_q[4] = {guide_at(r2[x - 2], r2[x], r1[x - 1], r3[x - 1]),
                               guide_at(r2[x], r2[x + 2], r1[x + 1], r3[x + 1]),
                               guide_at(r1[x - 1], r1[x + 1], r0[x], r2[x]),
                               guide_at(r3[x - 1], r3[x + 1], r2[x], r4[x])};
        double guide_mag = std::fabs(g);
        for (int k = 0; k < 4; ++k)
            guide_mag += std::fabs(g_q[k]);
        const double scale = edge_threshold * (guide_mag / 5) + 1e-30;
        double wsum = 0.0, vsum = 0.0, plain = 0.0, w2sum = 0.0;
        for (int k = 0; k < 4; ++k) {
            const double t = (g - g_q[k]) / scale;
            const double wk = 1.0 / (1.0 + t * t);
            wsum += wk;
            w2sum += wk * wk;
            vsum += wk * value[k];
            plain += value[k];
        }
        return {static_cast<float>(wsum > 0.0 ? vsum / wsum : plain / 4),
                static_cast<float>(wsum > 0.0 ? w2sum / (wsum * wsum) : 1.0 / 4)};
    }
};

static_assert(sensor_layout<checkerboard>);

} // namespace dtof
