#pragma once
// A sensor layout defined outside the library: a 2x2 mosaic. Each 2x2 block
// of one plane carries up to four subframes of one exposure, subframe j in
// cell j of the block (cell = 2 (y % 2) + x % 2, x the column, y the row), as
// a sensor with four interleaved modulation lines would measure them. The
// cell is a layout parameter of each subframe: meta.json says
//   "layout_parameters": {"cell": 2}
// A missing sample is the bilinear interpolation of the subframe's own
// lattice (spacing 2), extrapolated linearly past its first and last rows and
// columns, so a linear field is reproduced exactly everywhere.
//
// It has everything the library's tools ask of a layout: arrange() (the
// simulator, the capture sequencer and compare_layouts), validate() (meta.json
// checks), subframe_at() and scene_position() (rendering), demultiplex() with
// its noise scale, and demultiplex_mask() (saturation flags).
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include <dtof/layout/arrangement.hpp>
#include <dtof/layout/checks.hpp>
#include <dtof/layout/concept.hpp>

struct mosaic2x2 {
    static constexpr std::string_view name = "mosaic2x2";

    static int cell_at(int x, int y) { return 2 * (y % 2) + x % 2; }

    /// The subframe's cell; validate() has proved it is there and in 0..3.
    static int cell_of(const dtof::subframe& s) {
        return static_cast<int>(*s.layout_params.number("cell"));
    }

    int subframe_at(const dtof::capture_meta& m, int plane, int x, int y) const {
        const int c = cell_at(x, y);
        for (std::size_t j = 0; j < m.subframes.size(); ++j) {
            const auto& s = m.subframes[j];
            const double* cell = s.layout_params.number("cell");
            if (s.plane == plane && cell && *cell == c) return static_cast<int>(j);
        }
        return -1;
    }

    std::array<double, 2> scene_position(const dtof::capture_meta&, int, int x, int y) const {
        return {static_cast<double>(x), static_cast<double>(y)};
    }

    /// Up to four subframes, all on plane 0 in one exposure, subframe j in
    /// cell j, driven from modulation input j.
    dtof::arrangement arrange(int n) const {
        if (n > 4)
            throw dtof::layout_error("layout \"mosaic2x2\": a 2x2 block holds at most 4 "
                                     "subframes, not " +
                                     std::to_string(n));
        dtof::arrangement a;
        for (int j = 0; j < n; ++j) {
            dtof::placement p;
            p.slot = 0;
            p.input = j;
            p.layout_params.set("cell", static_cast<double>(j));
            a.subframes.push_back(p);
        }
        return a;
    }

    void validate(const dtof::capture_meta& m, int plane_count) const {
        namespace checks = dtof::layout_checks;
        const std::string pre = checks::prefix(name);
        checks::frame_and_planes(name, m, plane_count);
        if (m.width < 2 || m.height < 2)
            throw dtof::layout_error(pre + "a 2x2 block needs a frame of at least 2 x 2 pixels");
        if (!m.layout_params.empty())
            throw dtof::layout_error(pre + "takes no capture-level layout parameters, found \"" +
                                     m.layout_params.items().begin()->first + "\"");
        bool taken[64][4] = {};
        for (std::size_t j = 0; j < m.subframes.size(); ++j) {
            const auto& s = m.subframes[j];
            const std::string key = "subframes[" + std::to_string(j) + "].layout_parameters";
            if (s.pixels != dtof::pixel_set::all || s.sensor != 0)
                throw dtof::layout_error(pre + "subframes[" + std::to_string(j) +
                                         "] names \"pixels\" or \"sensor\"; a mosaic subframe is "
                                         "placed by its \"cell\" alone, on sensor 0");
            for (const auto& [k, v] : s.layout_params.items())
                if (k != "cell")
                    throw dtof::layout_error(pre + key + " has \"" + k +
                                             "\"; the mosaic knows only \"cell\"");
            const double* cell = s.layout_params.number("cell");
            if (!cell)
                throw dtof::layout_error(pre + key +
                                         ".cell is missing: each subframe names its "
                                         "cell of the 2x2 block, 0..3 (2 * row + column)");
            if (!(*cell == 0 || *cell == 1 || *cell == 2 || *cell == 3))
                throw dtof::layout_error(pre + key + ".cell is " + std::to_string(*cell) +
                                         "; a 2x2 block has the cells 0, 1, 2 and 3");
            if (s.plane >= 64)
                throw dtof::layout_error(pre + "at most 64 planes, subframes[" + std::to_string(j) +
                                         "] is on plane " + std::to_string(s.plane));
            bool& t = taken[s.plane][static_cast<int>(*cell)];
            if (t)
                throw dtof::layout_error(pre + key + ".cell " + std::to_string(int(*cell)) +
                                         " of plane " + std::to_string(s.plane) +
                                         " is already another subframe's");
            t = true;
        }
    }

    void demultiplex(const dtof::capture_meta& m, const dtof::raw_planes& raw, int subframe,
                     dtof::image_view<float> out, dtof::image_view<std::uint8_t> valid) const {
        demultiplex(m, raw, subframe, out, valid, dtof::image_view<float>{});
    }

    /// Bilinear on the subframe's lattice; the noise scale is the weights'
    /// sum of squares (1 where measured, 1/4 at a block centre, above 1 where
    /// the border extrapolates).
    void demultiplex(const dtof::capture_meta& m, const dtof::raw_planes& raw, int subframe,
                     dtof::image_view<float> out, dtof::image_view<std::uint8_t> valid,
                     dtof::image_view<float> noise_scale) const {
        const auto& s =
            dtof::layout_checks::demultiplex_checks(*this, m, raw, subframe, out, valid);
        const auto in = raw.view(s.plane);
        constexpr float nan = std::numeric_limits<float>::quiet_NaN();
        each_pixel(m, s, [&](int x, int y, const lattice_weights& w) {
            double v = 0.0, w2 = 0.0;
            bool ok = true;
            for (int k = 0; k < 4; ++k) {
                if (w.w[k] == 0.0) continue;
                const float sample = in(w.x[k], w.y[k]);
                ok = ok && std::isfinite(sample);
                v += w.w[k] * sample;
                w2 += w.w[k] * w.w[k];
            }
            out(x, y) = ok ? static_cast<float>(v) : nan;
            valid(x, y) = ok ? 1 : 0;
            if (noise_scale.data) noise_scale(x, y) = ok ? static_cast<float>(w2) : nan;
        });
    }

    /// A value is flagged if any sample it interpolates is.
    void demultiplex_mask(const dtof::capture_meta& m, const dtof::plane_stack<std::uint8_t>& masks,
                          int subframe, dtof::image_view<std::uint8_t> out) const {
        dtof::layout_checks::mask_shape(name, m, masks, subframe, out);
        const auto& s = m.subframes[static_cast<std::size_t>(subframe)];
        const auto in = masks.view(s.plane);
        each_pixel(m, s, [&](int x, int y, const lattice_weights& w) {
            std::uint8_t f = 0;
            for (int k = 0; k < 4; ++k)
                if (w.w[k] != 0.0 && in(w.x[k], w.y[k])) f = 1;
            out(x, y) = f;
        });
    }

  private:
    struct lattice_weights {
        int x[4], y[4];
        double w[4];
    };

    /// For every pixel: the (up to) four lattice samples of the subframe's
    /// cell around it and their bilinear weights.
    template <class Body>
    static void each_pixel(const dtof::capture_meta& m, const dtof::subframe& s, Body&& body) {
        const int c = cell_of(s), cx = c % 2, cy = c / 2;
        // lattice coordinates: sample k sits at pixel cx + 2k (columns), cy + 2k (rows)
        const int nx = (m.width - cx + 1) / 2, ny = (m.height - cy + 1) / 2;
        // beyond the first or last lattice sample the nearest two extrapolate
        // linearly, so that a linear field is exact up to the border
        auto axis = [](int p, int c0, int n, int& k0, int& k1, double& f) {
            const double u = (p - c0) / 2.0;
            if (n < 2) {
                k0 = k1 = 0;
                f = 0.0;
                return;
            }
            const int k = static_cast<int>(std::floor(u));
            k0 = k < 0 ? 0 : (k > n - 2 ? n - 2 : k);
            k1 = k0 + 1;
            f = u - k0;
        };
        for (int y = 0; y < m.height; ++y) {
            int ky0, ky1;
            double fy;
            axis(y, cy, ny, ky0, ky1, fy);
            for (int x = 0; x < m.width; ++x) {
                int kx0, kx1;
                double fx;
                axis(x, cx, nx, kx0, kx1, fx);
                lattice_weights w{{cx + 2 * kx0, cx + 2 * kx1, cx + 2 * kx0, cx + 2 * kx1},
                                  {cy + 2 * ky0, cy + 2 * ky0, cy + 2 * ky1, cy + 2 * ky1},
                                  {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy}};
                body(x, y, w);
            }
        }
    }
};

static_assert(dtof::sensor_layout<mosaic2x2>);
