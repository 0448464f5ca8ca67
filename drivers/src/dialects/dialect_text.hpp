#pragma once
// Text helpers shared by the SCPI dialects (drivers/src/dialects/*.cpp) and
// scpi_dialect.cpp: case, trimming, Siglent key-value answers, read-back
// checks. Internal to dtof::drivers; not installed.
#include <cctype>
#include <cmath>
#include <optional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "dtof/drivers/errors.hpp"
#include "dtof/drivers/scpi_dialect.hpp"

namespace dtof::drivers::dialect_text {

inline std::string upper(std::string_view s) {
    std::string u(s);
    for (auto& c : u)
        c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return u;
}

inline std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())))
        s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())))
        s.remove_suffix(1);
    return s;
}

inline std::string ch(int n) {
    return std::to_string(n);
}

/// "C1:BSWV WVTP,SINE,FRQ,100HZ,..." -> {WVTP: SINE, FRQ: 100HZ, ...}
inline std::map<std::string, std::string> parse_siglent_pairs(std::string_view response) {
    std::string_view body = trim(response);
    if (const auto sp = body.find(' '); sp != std::string_view::npos) body.remove_prefix(sp + 1);
    std::vector<std::string> fields;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= body.size(); ++i)
        if (i == body.size() || body[i] == ',') {
            fields.emplace_back(trim(body.substr(start, i - start)));
            start = i + 1;
        }
    std::map<std::string, std::string> kv;
    for (std::size_t i = 0; i + 1 < fields.size(); i += 2)
        kv[upper(fields[i])] = fields[i + 1];
    return kv;
}

inline std::string siglent_field(std::string_view response, const char* key) {
    const auto kv = parse_siglent_pairs(response);
    const auto it = kv.find(key);
    if (it == kv.end())
        throw instrument_error("Siglent BSWV? response '" + std::string(trim(response)) +
                               "' has no " + key + " field");
    return it->second;
}

inline std::string load_word(output_load l, const char* high_z, const char* fifty) {
    return l == output_load::high_z ? high_z : fifty;
}

/// The answer is one of `accepted` (case-insensitive).
inline state_check expect_word(std::string query, std::vector<std::string> accepted, std::string what) {
    return {query, [accepted, what](std::string_view r) -> std::optional<std::string> {
                const std::string got = upper(trim(r));
                for (const auto& a : accepted)
                    if (got == upper(a)) return std::nullopt;
                return what + " reads back as '" + std::string(trim(r)) + "', expected " +
                       accepted.front();
            }};
}

/// The answer is the number `want` to its printed resolution (or 1 ppm).
inline state_check expect_number(std::string query, double want, std::string what, std::string unit) {
    return {query, [want, what, unit](std::string_view r) -> std::optional<std::string> {
                const auto got = parse_scpi_number(r);
                if (std::fabs(got.value - want) <= got.resolution + 1e-6 * std::fabs(want) + 1e-12)
                    return std::nullopt;
                return what + " reads back as " + format_scpi_number(got.value) + " " + unit +
                       ", set " + format_scpi_number(want) + " " + unit;
            }};
}

/// An output load answer: 50 (ohm), or high impedance printed as INFinity or
/// 9.9E+37 (the SCPI "infinity").
inline state_check expect_load(std::string query, output_load want) {
    return {query, [want](std::string_view r) -> std::optional<std::string> {
                const std::string u = upper(trim(r));
                bool high = u.rfind("INF", 0) == 0 || u == "HZ" || u == "HIGHZ";
                bool fifty = false;
                if (!high) {
                    try {
                        const double v = parse_scpi_number(u).value;
                        high = v >= 9.9e37;
                        fifty = std::fabs(v - 50.0) < 1e-6;
                    } catch (const instrument_error&) {
                    }
                }
                if ((want == output_load::high_z && high) ||
                    (want == output_load::fifty_ohm && fifty))
                    return std::nullopt;
                return "output load reads back as '" + std::string(trim(r)) + "', expected " +
                       (want == output_load::high_z ? "high impedance" : "50 ohm");
            }};
}

} // namespace dtof::drivers::dialect_text
