#pragma once
// Physical quantities written as text, the way a user types them on a
// command line: a decimal number, then optionally a unit with an SI prefix,
// "30MHz", "1.5 ms", "+4Hz", "30e6". One parser for every place that reads
// such a value, strict about junk: "30MHzz", "30 M Hz", "1e400Hz" (beyond a
// double), "0x10Hz", "inf", "nan" and an empty text are errors that name the
// text, the quantity and the units it accepts.
//
// Units are matched without regard to case ("30mhz" is 30 MHz, "1.5MS" is
// 1.5 ms), so the prefixes of one unit never differ only by case: a unit
// lists the prefixes it accepts (frequency_unit: Hz, kHz, MHz, GHz;
// time_unit: s, ms, us, ns; speed_unit: m/s, km/s, mm/s; length_unit: m,
// cm, mm).
#include <cctype>
#include <charconv>
#include <cmath>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include "error.hpp"

namespace dtof {

/// An SI prefix a unit accepts, and its scale.
struct unit_prefix {
    std::string_view symbol; ///< "k", "M", "m", "u"; "" for the bare unit
    double scale = 1.0;
};

/// A unit and the prefixes written before it.
struct quantity_unit {
    std::string_view symbol;               ///< "Hz", "s"
    std::span<const unit_prefix> prefixes; ///< every accepted spelling; include {"", 1}
};

inline constexpr unit_prefix hertz_prefixes[] = {{"", 1.0}, {"k", 1e3}, {"M", 1e6}, {"G", 1e9}};
inline constexpr unit_prefix second_prefixes[] = {{"", 1.0}, {"m", 1e-3}, {"u", 1e-6}, {"n", 1e-9}};

inline constexpr unit_prefix speed_prefixes[] = {{"", 1.0}, {"k", 1e3}, {"m", 1e-3}};
inline constexpr unit_prefix metre_prefixes[] = {{"", 1.0}, {"c", 1e-2}, {"m", 1e-3}};

/// Frequency: Hz, kHz, MHz, GHz.
inline constexpr quantity_unit frequency_unit{"Hz", hertz_prefixes};
/// Time: s, ms, us, ns.
inline constexpr quantity_unit time_unit{"s", second_prefixes};
/// Speed: m/s, km/s, mm/s.
inline constexpr quantity_unit speed_unit{"m/s", speed_prefixes};
/// Length: m, cm, mm.
inline constexpr quantity_unit length_unit{"m", metre_prefixes};

/// A quantity split into its number and its unit as written ("30MHz": 30, "MHz").
struct quantity {
    double value = 0.0;
    std::string unit; ///< as written, surrounding spaces removed; empty: none
};

namespace detail {

inline std::string_view trim_spaces(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())))
        s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())))
        s.remove_suffix(1);
    return s;
}

inline bool same_letters(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) !=
            std::tolower(static_cast<unsigned char>(b[i])))
            return false;
    return true;
}

/// `what "text"` for messages: "the exposure \"1.5xs\"" or "\"1.5xs\"".
inline std::string naming(std::string_view text, std::string_view what) {
    std::string s = what.empty() ? std::string() : std::string(what) + " ";
    return s + "\"" + std::string(text) + "\"";
}

} // namespace detail

/// "Hz, kHz, MHz or GHz": the spellings a unit accepts.
inline std::string unit_spellings(const quantity_unit& u) {
    std::string s;
    for (std::size_t i = 0; i < u.prefixes.size(); ++i) {
        if (i > 0) s += i + 1 == u.prefixes.size() ? " or " : ", ";
        s += std::string(u.prefixes[i].symbol) + std::string(u.symbol);
    }
    return s;
}

/// Splits a quantity into its number and its unit text. The number is
/// decimal: an optional sign, digits with an optional decimal point, an
/// optional exponent ("-1.5e-3"); it must be finite and within the range of
/// a double. Throws dtof::domain_error naming `what` and the text.
inline quantity split_quantity(std::string_view text, std::string_view what = {}) {
    const std::string_view t = detail::trim_spaces(text);
    std::string_view num = t;
    bool plus = false;
    if (!num.empty() && num.front() == '+') {
        num.remove_prefix(1);
        plus = true;
    }
    const std::size_t lead = !num.empty() && num.front() == '-' ? 1 : 0;
    const bool starts_number =
        num.size() > lead && (std::isdigit(static_cast<unsigned char>(num[lead])) ||
                              (num[lead] == '.' && num.size() > lead + 1 &&
                               std::isdigit(static_cast<unsigned char>(num[lead + 1]))));
    if (!starts_number || (plus && lead))
        throw domain_error(detail::naming(t, what) + " is not a number with a unit");
    double v = 0.0;
    const auto r = std::from_chars(num.data(), num.data() + num.size(), v);
    if (r.ec == std::errc::result_out_of_range)
        throw domain_error(detail::naming(t, what) + " is beyond the range of a double");
    if (r.ec != std::errc() || !std::isfinite(v))
        throw domain_error(detail::naming(t, what) + " is not a number with a unit");
    quantity q;
    q.value = v;
    q.unit =
        std::string(detail::trim_spaces(std::string_view(r.ptr, num.data() + num.size() - r.ptr)));
    return q;
}

/// Parses a quantity in unit `u` and returns it in the bare unit (Hz, s):
/// "30MHz" -> 3e7, "1.5ms" -> 1.5e-3; a bare number is taken in the bare
/// unit ("30e6" -> 3e7). Throws dtof::domain_error naming `what`, the text
/// and the accepted units for anything else.
inline double parse_quantity(std::string_view text, const quantity_unit& u,
                             std::string_view what = {}) {
    const quantity q = split_quantity(text, what);
    if (q.unit.empty()) return q.value;
    for (const auto& p : u.prefixes) {
        if (q.unit.size() != p.symbol.size() + u.symbol.size()) continue;
        const std::string_view written(q.unit);
        if (detail::same_letters(written.substr(0, p.symbol.size()), p.symbol) &&
            detail::same_letters(written.substr(p.symbol.size()), u.symbol)) {
            const double v = q.value * p.scale;
            if (!std::isfinite(v))
                throw domain_error(detail::naming(detail::trim_spaces(text), what) +
                                   " is beyond the range of a double");
            return v;
        }
    }
    throw domain_error(detail::naming(detail::trim_spaces(text), what) + ": unknown unit \"" +
                       q.unit + "\"; expected " + unit_spellings(u) + " (or a plain number in " +
                       std::string(u.symbol) + ")");
}

} // namespace dtof
