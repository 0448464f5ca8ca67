#include "dtof/drivers/scpi_dialect.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include <dtof/core/constants.hpp>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

namespace {

std::string upper(std::string_view s) {
    std::string u(s);
    for (auto& c : u)
        c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return u;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())))
        s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())))
        s.remove_suffix(1);
    return s;
}

std::string ch(int n) {
    return std::to_string(n);
}

/// "C1:BSWV WVTP,SINE,FRQ,100HZ,..." -> {WVTP: SINE, FRQ: 100HZ, ...}
std::map<std::string, std::string> parse_siglent_pairs(std::string_view response) {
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

std::string siglent_field(std::string_view response, const char* key) {
    const auto kv = parse_siglent_pairs(response);
    const auto it = kv.find(key);
    if (it == kv.end())
        throw instrument_error("Siglent BSWV? response '" + std::string(trim(response)) +
                               "' has no " + key + " field");
    return it->second;
}

// Keysight Trueform Series (33500B, 33600A) Operating and Service Guide, SCPI
// Programming Reference: SOURce:FUNCtion, SOURce:FREQuency,
// SOURce:FREQuency:COUPle[:STATe], SOURce:VOLTage, SOURce:VOLTage:OFFSet,
// SOURce:VOLTage:UNIT, SOURce:PHASe, SOURce:PHASe:SYNChronize ("resets all
// phase generators in the instrument ... to establish a common, known phase
// relationship between channels"), UNIT:ANGLe, OUTPut, SYSTem:ERRor?.
class keysight_dialect final : public scpi_dialect {
  public:
    generator_family family() const override { return generator_family::keysight_trueform; }
    std::string name() const override { return "Keysight 33500B/33600A"; }
    std::vector<std::string> setup(int channels) const override {
        std::vector<std::string> c{"UNIT:ANGL DEG"};
        if (channels > 1) c.push_back("SOUR1:FREQ:COUP OFF");
        for (int n = 1; n <= channels; ++n)
            c.push_back("SOUR" + ch(n) + ":VOLT:UNIT VPP");
        return c;
    }
    std::vector<std::string> configure(int n, const sine_setting& s) const override {
        const std::string p = "SOUR" + ch(n);
        return {p + ":FUNC SIN", p + ":FREQ " + format_scpi_number(s.frequency_hz),
                p + ":VOLT " + format_scpi_number(s.amplitude_vpp),
                p + ":VOLT:OFFS " + format_scpi_number(s.offset_v),
                p + ":PHAS " + format_scpi_number(generator_phase_deg(s.phase_rad))};
    }
    std::vector<std::string> output_on(int n) const override { return {"OUTP" + ch(n) + " ON"}; }
    std::vector<std::string> phase_sync() const override { return {"SOUR1:PHAS:SYNC"}; }
    std::string frequency_query(int n) const override { return "SOUR" + ch(n) + ":FREQ?"; }
    readback_value parse_frequency(std::string_view r) const override {
        return parse_scpi_number(r);
    }
    std::string phase_query(int n) const override { return "SOUR" + ch(n) + ":PHAS?"; }
    readback_value parse_phase_deg(std::string_view r) const override {
        return parse_scpi_number(r);
    }
    std::optional<std::string> error_query() const override { return "SYST:ERR?"; }
};

// RIGOL Programming Guide, DG1000Z Series Function/Arbitrary Waveform
// Generator, PGB09103-1110 (Feb 2014): [:SOURce<n>]:APPLy:SINusoid
// <freq>,<amp>,<offset>,<phase> (phase in degrees, 0..360),
// [:SOURce<n>]:FREQuency[:FIXed]?, [:SOURce<n>]:PHASe[:ADJust]?,
// [:SOURce<n>]:PHASe:INITiate ("execute align phase operation"),
// :COUPling[:STATe], :OUTPut<n>[:STATe], :SYSTem:ERRor?. Queries answer
// with 7 significant digits ("3.000067E+07").
class rigol_dialect final : public scpi_dialect {
  public:
    generator_family family() const override { return generator_family::rigol_dg1000z; }
    std::string name() const override { return "Rigol DG1000Z"; }
    std::vector<std::string> setup(int) const override { return {":COUP OFF"}; }
    std::vector<std::string> configure(int n, const sine_setting& s) const override {
        return {":SOUR" + ch(n) + ":APPL:SIN " + format_scpi_number(s.frequency_hz) + "," +
                format_scpi_number(s.amplitude_vpp) + "," + format_scpi_number(s.offset_v) + "," +
                format_scpi_number(generator_phase_deg(s.phase_rad))};
    }
    std::vector<std::string> output_on(int n) const override { return {":OUTP" + ch(n) + " ON"}; }
    std::vector<std::string> phase_sync() const override { return {":SOUR1:PHAS:INIT"}; }
    std::string frequency_query(int n) const override { return ":SOUR" + ch(n) + ":FREQ?"; }
    readback_value parse_frequency(std::string_view r) const override {
        return parse_scpi_number(r);
    }
    std::string phase_query(int n) const override { return ":SOUR" + ch(n) + ":PHAS?"; }
    readback_value parse_phase_deg(std::string_view r) const override {
        return parse_scpi_number(r);
    }
    std::optional<std::string> error_query() const override { return ":SYST:ERR?"; }
};

// Siglent SDG Series Arbitrary Waveform Generator Programming Guide
// PG02_E05C: <channel>:BaSic_WaVe WVTP,SINE,FRQ,..,AMP,..,OFST,..,PHSE,..
// (3.4; Hz, Vpp, V, degrees 0..360), <channel>:OUTPut ON (3.3), EQPHASE
// (3.11, phase synchronisation of the two channels), COUPling (3.26; only
// with TRACE off can the others be set), MODE PHASELOCKED|INDEPENDENT
// (3.43). The guide lists no error queue query, so the whole BSWV? state is
// read back and compared instead.
class siglent_dialect final : public scpi_dialect {
  public:
    generator_family family() const override { return generator_family::siglent_sdg; }
    std::string name() const override { return "Siglent SDG X series"; }
    std::vector<std::string> setup(int) const override {
        return {"COUP TRACE,OFF", "COUP FCOUP,OFF", "COUP PCOUP,OFF", "COUP ACOUP,OFF",
                "MODE PHASELOCKED"};
    }
    std::vector<std::string> configure(int n, const sine_setting& s) const override {
        return {"C" + ch(n) + ":BSWV WVTP,SINE,FRQ," + format_scpi_number(s.frequency_hz) +
                ",AMP," + format_scpi_number(s.amplitude_vpp) + ",OFST," +
                format_scpi_number(s.offset_v) + ",PHSE," +
                format_scpi_number(generator_phase_deg(s.phase_rad))};
    }
    std::vector<std::string> output_on(int n) const override { return {"C" + ch(n) + ":OUTP ON"}; }
    std::vector<std::string> phase_sync() const override { return {"EQPHASE"}; }
    std::string frequency_query(int n) const override { return "C" + ch(n) + ":BSWV?"; }
    readback_value parse_frequency(std::string_view r) const override {
        return parse_scpi_number(siglent_field(r, "FRQ"));
    }
    std::string phase_query(int n) const override { return "C" + ch(n) + ":BSWV?"; }
    readback_value parse_phase_deg(std::string_view r) const override {
        return parse_scpi_number(siglent_field(r, "PHSE"));
    }
    std::optional<std::string> error_query() const override { return std::nullopt; }
    std::optional<std::string> state_query(int n) const override { return "C" + ch(n) + ":BSWV?"; }
    std::vector<std::string> state_mismatches(std::string_view r,
                                              const sine_setting& s) const override {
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
};

} // namespace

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

readback_value parse_scpi_number(std::string_view text) {
    std::string_view t = trim(text);
    // Strip a unit suffix ("HZ", "V", "S", "Vpp"): letters after the number,
    // but not the exponent marker of "1.5E+07".
    std::size_t end = t.size();
    while (end > 0 && std::isalpha(static_cast<unsigned char>(t[end - 1])))
        --end;
    std::string num(t.substr(0, end));
    if (!num.empty() && (num.back() == 'E' || num.back() == 'e')) num.pop_back();
    if (num.empty())
        throw instrument_error("expected a number from the instrument, got '" + std::string(t) +
                               "'");
    char* stop = nullptr;
    const double v = std::strtod(num.c_str(), &stop);
    if (stop == num.c_str() || *stop != '\0' || !std::isfinite(v))
        throw instrument_error("expected a number from the instrument, got '" + std::string(t) +
                               "'");
    // Resolution: half a unit of the last mantissa digit, scaled by the exponent.
    const auto e_pos = num.find_first_of("eE");
    const std::string mant = num.substr(0, e_pos);
    const int exponent = e_pos == std::string::npos ? 0 : std::atoi(num.c_str() + e_pos + 1);
    const auto dot = mant.find('.');
    const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mant.size() - dot - 1);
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

double generator_phase_deg(double psi_rad) {
    double d = std::fmod(psi_rad * 180.0 / pi + 90.0, 360.0);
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

std::optional<std::string> scpi_dialect::state_query(int) const {
    return std::nullopt;
}

std::vector<std::string> scpi_dialect::state_mismatches(std::string_view,
                                                        const sine_setting&) const {
    return {};
}

std::unique_ptr<scpi_dialect> make_keysight_dialect() {
    return std::make_unique<keysight_dialect>();
}
std::unique_ptr<scpi_dialect> make_rigol_dialect() {
    return std::make_unique<rigol_dialect>();
}
std::unique_ptr<scpi_dialect> make_siglent_dialect() {
    return std::make_unique<siglent_dialect>();
}

std::unique_ptr<scpi_dialect> make_dialect(generator_family f) {
    switch (f) {
    case generator_family::keysight_trueform:
        return make_keysight_dialect();
    case generator_family::rigol_dg1000z:
        return make_rigol_dialect();
    case generator_family::siglent_sdg:
        return make_siglent_dialect();
    }
    throw driver_error("unknown generator family");
}

std::unique_ptr<scpi_dialect> dialect_for(const instrument_identity& id) {
    const std::string m = upper(id.manufacturer), model = upper(id.model);
    if ((m.find("KEYSIGHT") != std::string::npos || m.find("AGILENT") != std::string::npos) &&
        (model.rfind("335", 0) == 0 || model.rfind("336", 0) == 0))
        return make_keysight_dialect();
    if (m.find("RIGOL") != std::string::npos && model.rfind("DG1", 0) == 0 && model.back() == 'Z')
        return make_rigol_dialect();
    if (m.find("SIGLENT") != std::string::npos && model.rfind("SDG", 0) == 0)
        return make_siglent_dialect();
    throw instrument_error("'" + id.raw +
                           "' is not a supported signal generator; supported are Keysight/Agilent "
                           "33500B and 33600A, Rigol DG1000Z, and Siglent SDG X series");
}

} // namespace dtof::drivers
