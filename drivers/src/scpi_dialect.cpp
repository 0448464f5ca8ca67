#include "dtof/drivers/scpi_dialect.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <span>

#include <dtof/core/constants.hpp>

#include "dtof/drivers/dialect_registry.hpp"
#include "dtof/drivers/errors.hpp"
#include "dialects/dialect_text.hpp"

namespace dtof::drivers {

using namespace dialect_text;


instrument_identity parse_idn(std::string_view response) {
    std::string_view r = trim(response);
    // SDG800/1000/5000 answer "*IDN SDG,<model>,..." (PG02_E05C 3.1.1, format 1).
    if (r.size() > 5 && upper(r.substr(0, 5)) == "*IDN ") r.remove_prefix(5);
    std::vector<std::string> f;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= r.size(); ++i)
        if (i == r.size() || r[i] == ',') {
            f.emplace_back(trim(r.substr(start, i - start)));
            start = i + 1;
        }
    if (f.size() < 2 || f[0].empty() || f[1].empty())
        throw instrument_error("*IDN? answered '" + std::string(r) +
                               "', expected 'manufacturer,model,serial,firmware'");
    instrument_identity id;
    id.raw = std::string(r);
    id.manufacturer = f[0];
    id.model = f[1];
    if (f.size() > 2) id.serial = f[2];
    if (f.size() > 3) id.firmware = f[3];
    if (upper(id.manufacturer) == "SDG") id.manufacturer = "Siglent Technologies";
    return id;
}

namespace {

[[noreturn]] void not_a_number(std::string_view t, const std::string& why) {
    std::string shown(t.substr(0, 64));
    if (t.size() > 64) shown += "...";
    throw instrument_error("expected a number from the instrument, got '" + shown + "' (" + why +
                           ")");
}

bool is_digit(char c) {
    return c >= '0' && c <= '9';
}

} // namespace

readback_value parse_scpi_number(std::string_view text) {
    // IEEE 488.2 <NRf> (7.7.2: NR1 "30000000", NR2 "30000666.6667", NR3
    // "+3.000067E+07") and the unit suffix Siglent appends ("HZ", "V", "S",
    // "Vrms"). Nothing else: no hex, no "INF"/"NAN", no spaces inside.
    const std::string_view t = trim(text);
    std::size_t i = 0;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    int digits = 0, decimals = 0;
    bool nonzero = false;
    for (; i < t.size() && is_digit(t[i]); ++i, ++digits)
        nonzero = nonzero || t[i] != '0';
    if (i < t.size() && t[i] == '.')
        for (++i; i < t.size() && is_digit(t[i]); ++i, ++digits, ++decimals)
            nonzero = nonzero || t[i] != '0';
    const std::size_t mant_end = i;
    if (digits == 0) not_a_number(t, "no digits");
    if (digits > max_scpi_digits)
        not_a_number(t, std::to_string(digits) + " digits, more than an instrument prints (" +
                            std::to_string(max_scpi_digits) + ")");
    int exponent = 0;
    if (i < t.size() && (t[i] == 'E' || t[i] == 'e') && i + 1 < t.size() &&
        (is_digit(t[i + 1]) ||
         ((t[i + 1] == '+' || t[i + 1] == '-') && i + 2 < t.size() && is_digit(t[i + 2])))) {
        ++i;
        const bool negative = t[i] == '-';
        if (t[i] == '+' || t[i] == '-') ++i;
        int e = 0, e_digits = 0;
        for (; i < t.size() && is_digit(t[i]); ++i, ++e_digits)
            if (e_digits < 4) e = e * 10 + (t[i] - '0');
        if (e_digits > 3 || e > max_scpi_exponent)
            not_a_number(t, "exponent out of range (at most " + std::to_string(max_scpi_exponent) +
                                " in magnitude)");
        exponent = negative ? -e : e;
    }
    const std::string_view unit = t.substr(i);
    static constexpr std::string_view units[] = {"HZ", "V", "VPP", "VRMS", "S", "DEG", "OHM"};
    if (!unit.empty() && std::none_of(std::begin(units), std::end(units),
                                      [&](std::string_view u) { return upper(unit) == u; }))
        not_a_number(t, "'" + std::string(unit.substr(0, 16)) +
                            "' is neither an exponent nor a unit (HZ, V, VPP, VRMS, S, DEG, OHM)");
    // A zero printed with a larger exponent than its digits need would claim
    // a resolution coarser than zero's own digits ("0E5" = 0 +- 50000).
    if (!nonzero && exponent - decimals > 0)
        not_a_number(t, "a zero with exponent " + std::to_string(exponent) +
                            " (instruments print zero with exponent 0)");
    std::string num(t.substr(0, mant_end));
    num += "e" + std::to_string(exponent);
    const double v = std::strtod(num.c_str(), nullptr);
    if (!std::isfinite(v)) not_a_number(t, "beyond the range of a double");
    // Resolution: half a unit of the last mantissa digit, scaled by the
    // exponent (both bounded, so this cannot overflow).
    return {v, 0.5 * std::pow(10.0, exponent - decimals)};
}

std::string format_scpi_number(double v, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    std::string s = buf;
    if (s.find('.') != std::string::npos) {
        while (!s.empty() && s.back() == '0')
            s.pop_back();
        if (!s.empty() && s.back() == '.') s.pop_back();
    }
    if (s == "-0") s = "0";
    return s;
}

double generator_phase_deg(double psi_rad, int sign) {
    double d = std::fmod((sign < 0 ? -1.0 : 1.0) * (psi_rad * 180.0 / pi + 90.0), 360.0);
    if (d < 0) d += 360.0;
    // Values within rounding of 360 print as 360; keep the range half-open.
    if (d >= 360.0 - 1e-9) d = 0.0;
    return d;
}

double model_phase_rad(double generator_deg) {
    double r = std::fmod((generator_deg - 90.0) * pi / 180.0, two_pi);
    if (r <= -pi) r += two_pi;
    if (r > pi) r -= two_pi;
    return r;
}

std::optional<std::string> scpi_dialect::parse_error(std::string_view response) const {
    const std::string_view r = trim(response);
    int code = 0;
    std::string_view digits = r;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    const auto res = std::from_chars(digits.data(), digits.data() + digits.size(), code);
    if (res.ec == std::errc() && code == 0) return std::nullopt;
    return std::string(r);
}

std::vector<std::string> siglent_bswv_mismatches(std::string_view r, const sine_setting& s) {
    std::vector<std::string> bad;
    const std::string type = upper(siglent_field(r, "WVTP"));
    if (type != "SINE") bad.push_back("waveform " + type + ", expected SINE");
    const auto check = [&](const char* key, double want, const char* unit) {
        const auto got = parse_scpi_number(siglent_field(r, key));
        if (std::fabs(got.value - want) > got.resolution + 1e-9 * std::fabs(want))
            bad.push_back(std::string(key) + " " + format_scpi_number(got.value) + " " + unit +
                          ", expected " + format_scpi_number(want) + " " + unit);
    };
    check("AMP", s.amplitude_vpp, "Vpp");
    check("OFST", s.offset_v, "V");
    return bad;
}

model_limits limits_for(const instrument_identity& id, generator_family f) {
    const auto& t = dialect_of(f).models;
    const std::string m = upper(trim(id.model));
    for (const auto& r : t)
        if (m == r.model)
            return {std::string(r.model), r.max_sine_hz, r.phase_resolution_deg};
    model_limits worst{"unknown model '" + id.model + "' (assumed the family's lowest limits)",
                       t.empty() ? 0.0 : t.front().max_sine_hz,
                       t.empty() ? 0.0 : t.front().phase_resolution_deg};
    for (const auto& r : t) {
        worst.max_sine_hz = std::min(worst.max_sine_hz, r.max_sine_hz);
        worst.phase_resolution_deg = std::max(worst.phase_resolution_deg, r.phase_resolution_deg);
    }
    return worst;
}

std::unique_ptr<scpi_dialect> make_keysight_dialect() {
    return make_dialect(generator_family::keysight_trueform);
}
std::unique_ptr<scpi_dialect> make_rigol_dialect() {
    return make_dialect(generator_family::rigol_dg1000z);
}
std::unique_ptr<scpi_dialect> make_siglent_dialect() {
    return make_dialect(generator_family::siglent_sdg);
}

std::unique_ptr<scpi_dialect> make_dialect(generator_family f) {
    return dialect_of(f).make();
}

std::unique_ptr<scpi_dialect> dialect_for(const instrument_identity& id) {
    if (const auto* e = match_identity(id)) return e->make();
    throw instrument_error("'" + id.raw + "' is not a supported signal generator; supported are " +
                           supported_generators());
}

} // namespace dtof::drivers
