#pragma once
// A calibration sweep: a static flat target imaged again and again while the
// sensor modulation is offset in phase and frequency (docs/calibration.md).
// The illumination is never touched.
//
// Physics, with the conventions of model.md (sensor harmonic m is
// cos(m (w_j t + psi_j) + eta_m), illumination harmonic n is received as
// cos(n w_g (t - L(t)/c) + theta_n)):
//  - A phase offset dpsi turns every term of sensor harmonic m by m dpsi. For
//    the terms of matching order (m = n, the ones an orthogonal plan keeps)
//    that is exactly an extra phase delay dpsi of the light: the depth of a
//    co-located rig reads d + c dpsi / (2 w_g).
//  - A frequency offset df moves sensor harmonic m to m (w_j + 2 pi df). For
//    the terms of matching order that is exactly a radial velocity
//    v = -c df / (2 f_g) of a static target (towards the camera positive; the
//    Doppler shift n 2 v w_g / c of harmonic n, model.md), including the
//    phase drift from subframe to subframe. Terms of different order
//    (m != n) and the sum frequencies differ slightly.
//
// Text form (parse_sweep_spec): "phases=8,frequency_offsets_hz=0,4,-4".
// Keys, each at most once, in any order; a value without a key belongs to
// the key before it:
//    phases=N                    phase steps over one turn, N >= 1 (default 8)
//    frequency_offsets_hz=F,...  sensor frequency offsets (default 0); plain
//                                numbers are Hz, Hz / kHz / MHz suffixes are
//                                accepted (core/quantity.hpp); no duplicates
//
// Order of steps (sweep_spec::steps): frequency-major. For each frequency
// offset, the phases 2 pi k / N, k = 0 .. N - 1. The offset 0, when listed,
// comes first wherever it was written, so step 0 is the nominal capture;
// the other offsets follow in the order written.
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "../core/capture.hpp"
#include "../core/constants.hpp"
#include "../core/error.hpp"
#include "../core/quantity.hpp"

namespace dtof {

/// One step of a sweep: what is added to every subframe's sensor modulation.
struct sweep_step {
    double phase_offset_rad = 0;
    double frequency_offset_hz = 0;
};

struct sweep_spec {
    int phases = 8;                                ///< phase steps over one turn
    std::vector<double> frequency_offsets_hz{0.0}; ///< sensor frequency offsets [Hz]

    /// Every step, frequency-major (see the header comment); phases * offsets steps.
    /// Throws dtof::domain_error for phases < 1, no offsets, a non-finite or
    /// duplicate offset.
    std::vector<sweep_step> steps() const {
        if (phases < 1)
            throw domain_error("sweep: phases must be at least 1, got " + std::to_string(phases));
        if (frequency_offsets_hz.empty())
            throw domain_error("sweep: give at least one frequency offset (0 for none)");
        std::vector<double> order;
        for (double f : frequency_offsets_hz) {
            if (!std::isfinite(f))
                throw domain_error("sweep: the frequency offsets must be finite numbers of Hz");
            for (double g : order)
                if (g == f)
                    throw domain_error("sweep: the frequency offset " + std::to_string(f) +
                                       " Hz is listed twice");
            if (f == 0.0)
                order.insert(order.begin(), 0.0);
            else
                order.push_back(f);
        }
        std::vector<sweep_step> out;
        out.reserve(order.size() * static_cast<std::size_t>(phases));
        for (double f : order)
            for (int k = 0; k < phases; ++k)
                out.push_back({two_pi * static_cast<double>(k) / static_cast<double>(phases), f});
        return out;
    }
};

namespace detail {

inline constexpr const char* sweep_expected =
    "expected phases=N,frequency_offsets_hz=F[,F...] with N >= 1 and distinct offsets in Hz, "
    "e.g. \"phases=8,frequency_offsets_hz=0,4,-4\"";

[[noreturn]] inline void sweep_fail(std::string_view text, const std::string& what) {
    throw domain_error("sweep \"" + std::string(text) + "\": " + what + "; " + sweep_expected);
}

/// phase + offset wrapped into [0, 2 pi).
inline double sweep_wrap_turn(double x) {
    double r = x - two_pi * std::floor(x / two_pi);
    if (!(r < two_pi)) r = 0.0;
    if (r < 0.0) r = 0.0;
    return r;
}

} // namespace detail

/// Parses the text form of a sweep (see the header comment). Throws
/// dtof::domain_error quoting the text and saying what is expected.
inline sweep_spec parse_sweep_spec(std::string_view text) {
    const std::string_view whole = detail::trim_spaces(text);
    if (whole.empty()) detail::sweep_fail(text, "the sweep is empty");
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= whole.size(); ++i)
        if (i == whole.size() || whole[i] == ',') {
            parts.push_back(detail::trim_spaces(whole.substr(start, i - start)));
            start = i + 1;
        }
    sweep_spec spec;
    bool have_phases = false, have_offsets = false;
    std::string key; // the key that values without one belong to
    for (const auto part : parts) {
        if (part.empty()) detail::sweep_fail(text, "an empty item (two commas, or a trailing one)");
        std::string_view value = part;
        const auto eq = part.find('=');
        if (eq != std::string_view::npos) {
            key = std::string(detail::trim_spaces(part.substr(0, eq)));
            value = detail::trim_spaces(part.substr(eq + 1));
            if (key == "phases") {
                if (have_phases) detail::sweep_fail(text, "the key \"phases\" is given twice");
                have_phases = true;
            } else if (key == "frequency_offsets_hz") {
                if (have_offsets)
                    detail::sweep_fail(text, "the key \"frequency_offsets_hz\" is given twice");
                have_offsets = true;
                spec.frequency_offsets_hz.clear();
            } else {
                detail::sweep_fail(text, "unknown key \"" + key +
                                             "\" (the keys are phases and frequency_offsets_hz)");
            }
            if (value.empty()) detail::sweep_fail(text, "the key \"" + key + "\" has no value");
        } else if (key.empty()) {
            detail::sweep_fail(text, "\"" + std::string(part) + "\" has no key");
        } else if (key == "phases") {
            detail::sweep_fail(text, "phases takes one value, got another one \"" +
                                         std::string(part) + "\"");
        }
        if (key == "phases") {
            int n = 0;
            const char* first = value.data();
            const char* last = value.data() + value.size();
            const auto r = std::from_chars(first, last, n);
            if (r.ec != std::errc() || r.ptr != last)
                detail::sweep_fail(text,
                                   "phases \"" + std::string(value) + "\" is not a whole number");
            if (n < 1)
                detail::sweep_fail(text, "phases must be at least 1, got " + std::to_string(n));
            if (n > 100000)
                detail::sweep_fail(text, "phases " + std::to_string(n) + " is more than 100000");
            spec.phases = n;
        } else {
            double f = 0.0;
            try {
                f = parse_quantity(value, frequency_unit, "the frequency offset");
            } catch (const domain_error& e) {
                detail::sweep_fail(text, e.what());
            }
            for (double g : spec.frequency_offsets_hz)
                if (g == f)
                    detail::sweep_fail(text, "the frequency offset \"" + std::string(value) +
                                                 "\" is listed twice");
            spec.frequency_offsets_hz.push_back(f);
        }
    }
    return spec;
}

/// The capture meta of one sweep step: `s.phase_offset_rad` added to every
/// subframe's phase_rad (wrapped into [0, 2 pi)) and `s.frequency_offset_hz`
/// to every subframe's sensor_frequency_hz; the illumination, timing, layout
/// and everything else as in `nominal`. Throws dtof::domain_error for a
/// non-finite offset or a sensor frequency that would not stay positive.
inline capture_meta apply_sweep_step(const capture_meta& nominal, const sweep_step& s) {
    if (!std::isfinite(s.phase_offset_rad) || !std::isfinite(s.frequency_offset_hz))
        throw domain_error("apply_sweep_step: the offsets must be finite");
    capture_meta m = nominal;
    for (auto& sf : m.subframes) {
        sf.phase_rad = detail::sweep_wrap_turn(sf.phase_rad + s.phase_offset_rad);
        const double f = sf.sensor_frequency_hz + s.frequency_offset_hz;
        if (!(f > 0.0))
            throw domain_error(
                "apply_sweep_step: the frequency offset " + std::to_string(s.frequency_offset_hz) +
                " Hz makes a sensor frequency " + std::to_string(f) + " Hz, not positive");
        sf.sensor_frequency_hz = f;
    }
    return m;
}

} // namespace dtof
