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

std::string load_word(output_load l, const char* high_z, const char* fifty) {
    return l == output_load::high_z ? high_z : fifty;
}

/// The answer is one of `accepted` (case-insensitive).
state_check expect_word(std::string query, std::vector<std::string> accepted, std::string what) {
    return {query, [accepted, what](std::string_view r) -> std::optional<std::string> {
                const std::string got = upper(trim(r));
                for (const auto& a : accepted)
                    if (got == upper(a)) return std::nullopt;
                return what + " reads back as '" + std::string(trim(r)) + "', expected " +
                       accepted.front();
            }};
}

/// The answer is the number `want` to its printed resolution (or 1 ppm).
state_check expect_number(std::string query, double want, std::string what, std::string unit) {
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
state_check expect_load(std::string query, output_load want) {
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

// Keysight Trueform Series (33500B, 33600A) Operating and Service Guide, SCPI
// Programming Reference: SOURce:FUNCtion, SOURce:FREQuency,
// SOURce:FREQuency:COUPle[:STATe], SOURce:VOLTage:COUPle[:STATe],
// SOURce:TRACk {ON|OFF|INVerted}, SOURce:VOLTage, SOURce:VOLTage:OFFSet,
// SOURce:VOLTage:UNIT, SOURce:PHASe (the start phase), SOURce:PHASe:SYNChronize
// ("resets all phase generators in the instrument ... to establish a common,
// known phase relationship between channels"), SOURce:BURSt:STATe,
// SOURce:SWEep:STATe, SOURce:AM|FM|PM|FSKey:STATe, OUTPut:LOAD
// {<ohms>|INFinity} (query: +9.9E+37 for INFinity), ROSCillator:SOURce
// {INTernal|EXTernal}, ROSCillator:SOURce:AUTO, UNIT:ANGLe, OUTPut,
// SYSTem:ERRor?, *RST, *CLS, *OPC?.
class keysight_dialect final : public scpi_dialect {
  public:
    generator_family family() const override { return generator_family::keysight_trueform; }
    std::string name() const override { return "Keysight 33500B/33600A"; }
    std::vector<std::string> setup(const instrument_setup& st) const override {
        std::vector<std::string> c{"UNIT:ANGL DEG"};
        if (st.channels > 1) {
            c.push_back("SOUR1:FREQ:COUP OFF");
            c.push_back("SOUR1:VOLT:COUP OFF");
            c.push_back("SOUR1:TRAC OFF");
        }
        for (int n = 1; n <= st.channels; ++n) {
            const std::string p = "SOUR" + ch(n);
            for (const char* m : {":BURS:STAT OFF", ":SWE:STAT OFF", ":AM:STAT OFF", ":FM:STAT OFF",
                                  ":PM:STAT OFF", ":FSK:STAT OFF", ":VOLT:UNIT VPP"})
                c.push_back(p + m);
            c.push_back("OUTP" + ch(n) + ":LOAD " + load_word(st.load, "INF", "50"));
        }
        c.push_back("ROSC:SOUR:AUTO OFF");
        c.push_back(st.reference == reference_clock::internal ? "ROSC:SOUR INT" : "ROSC:SOUR EXT");
        return c;
    }
    std::vector<state_check> setup_checks(const instrument_setup& st) const override {
        std::vector<state_check> c;
        if (st.channels > 1) {
            c.push_back(expect_word("SOUR1:FREQ:COUP?", {"0", "OFF"}, "frequency coupling"));
            c.push_back(expect_word("SOUR1:TRAC?", {"OFF"}, "channel tracking"));
        }
        for (int n = 1; n <= st.channels; ++n)
            c.push_back(expect_word("SOUR" + ch(n) + ":BURS:STAT?", {"0", "OFF"},
                                    "channel " + ch(n) + " burst"));
        c.push_back(expect_word("ROSC:SOUR?",
                                {st.reference == reference_clock::internal ? "INT" : "EXT"},
                                "reference clock"));
        return c;
    }
    std::vector<std::string> configure(int n, const sine_setting& s) const override {
        const std::string p = "SOUR" + ch(n);
        return {p + ":FUNC SIN", p + ":FREQ " + format_scpi_number(s.frequency_hz),
                p + ":VOLT " + format_scpi_number(s.amplitude_vpp),
                p + ":VOLT:OFFS " + format_scpi_number(s.offset_v),
                p + ":PHAS " + format_scpi_number(generator_phase_deg(s.phase_rad, phase_sign()))};
    }
    std::vector<state_check> channel_checks(int n, const sine_setting& s,
                                            output_load load) const override {
        const std::string p = "SOUR" + ch(n);
        return {expect_word(p + ":FUNC?", {"SIN"}, "waveform"),
                expect_number(p + ":VOLT?", s.amplitude_vpp, "amplitude", "Vpp"),
                expect_number(p + ":VOLT:OFFS?", s.offset_v, "offset", "V"),
                expect_load("OUTP" + ch(n) + ":LOAD?", load),
                expect_word("OUTP" + ch(n) + "?", {"1", "ON"}, "output")};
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
// <freq>,<amp>,<offset>,<phase> (phase in degrees, 0..360, the start phase),
// [:SOURce<n>]:FREQuency[:FIXed]?, [:SOURce<n>]:PHASe[:ADJust]?,
// [:SOURce<n>]:PHASe:INITiate ("execute align phase operation"),
// [:SOURce<n>]:FUNCtion?, [:SOURce<n>]:VOLTage[:LEVel][:IMMediate][:AMPLitude]?,
// [:SOURce<n>]:VOLTage:OFFSet?, [:SOURce<n>]:VOLTage:UNIT VPP,
// [:SOURce<n>]:BURSt[:STATe], [:SOURce<n>]:SWEep:STATe, [:SOURce<n>]:MOD[:STATe],
// :COUPling[:STATe], :OUTPut<n>[:STATe], :OUTPut<n>:LOAD <ohms>|INFinity,
// :SYSTem:ROSCillator:SOURce INTernal|EXTernal, :SYSTem:ERRor?. Queries
// answer with 7 significant digits ("3.000067E+07").
class rigol_dialect final : public scpi_dialect {
  public:
    generator_family family() const override { return generator_family::rigol_dg1000z; }
    std::string name() const override { return "Rigol DG1000Z"; }
    std::vector<std::string> setup(const instrument_setup& st) const override {
        std::vector<std::string> c{":COUP OFF"};
        for (int n = 1; n <= st.channels; ++n) {
            const std::string p = ":SOUR" + ch(n);
            for (const char* m : {":BURS OFF", ":SWE:STAT OFF", ":MOD OFF", ":VOLT:UNIT VPP"})
                c.push_back(p + m);
            c.push_back(":OUTP" + ch(n) + ":LOAD " + load_word(st.load, "INF", "50"));
        }
        c.push_back(st.reference == reference_clock::internal ? ":SYST:ROSC:SOUR INT"
                                                              : ":SYST:ROSC:SOUR EXT");
        return c;
    }
    std::vector<state_check> setup_checks(const instrument_setup& st) const override {
        std::vector<state_check> c{expect_word(":COUP?", {"OFF", "0"}, "channel coupling")};
        for (int n = 1; n <= st.channels; ++n)
            c.push_back(expect_word(":SOUR" + ch(n) + ":BURS?", {"OFF", "0"},
                                    "channel " + ch(n) + " burst"));
        c.push_back(
            expect_word(":SYST:ROSC:SOUR?",
                        {st.reference == reference_clock::internal ? "INT" : "EXT",
                         st.reference == reference_clock::internal ? "INTERNAL" : "EXTERNAL"},
                        "reference clock"));
        return c;
    }
    std::vector<std::string> configure(int n, const sine_setting& s) const override {
        return {":SOUR" + ch(n) + ":APPL:SIN " + format_scpi_number(s.frequency_hz) + "," +
                format_scpi_number(s.amplitude_vpp) + "," + format_scpi_number(s.offset_v) + "," +
                format_scpi_number(generator_phase_deg(s.phase_rad, phase_sign()))};
    }
    std::vector<state_check> channel_checks(int n, const sine_setting& s,
                                            output_load load) const override {
        const std::string p = ":SOUR" + ch(n);
        return {expect_word(p + ":FUNC?", {"SIN", "SINUSOID"}, "waveform"),
                expect_number(p + ":VOLT?", s.amplitude_vpp, "amplitude", "Vpp"),
                expect_number(p + ":VOLT:OFFS?", s.offset_v, "offset", "V"),
                expect_load(":OUTP" + ch(n) + ":LOAD?", load),
                expect_word(":OUTP" + ch(n) + "?", {"ON", "1"}, "output")};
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
// (3.4; Hz, Vpp, V, degrees 0..360), <channel>:OUTPut ON|OFF,LOAD,<50|HZ>
// (3.3), <channel>:BursTWaVe STATE,OFF (3.7), <channel>:SweepWaVe STATE,OFF
// (3.6), <channel>:MoDulateWaVe STATE,OFF (3.5), EQPHASE (3.11, phase
// synchronisation of the two channels), COUPling TRACE|FCOUP|PCOUP|ACOUP,OFF
// (3.26), ROSCillator INT|EXT (3.24), MODE PHASELOCKED|INDEPENDENT (3.43;
// firmware also spells it PHASE-LOCKED, so both are tried and accepted). The
// guide lists no error queue query, so the whole BSWV? state is read back.
class siglent_dialect final : public scpi_dialect {
  public:
    generator_family family() const override { return generator_family::siglent_sdg; }
    std::string name() const override { return "Siglent SDG X series"; }
    std::vector<std::string> setup(const instrument_setup& st) const override {
        std::vector<std::string> c{"COUP TRACE,OFF", "COUP FCOUP,OFF", "COUP PCOUP,OFF",
                                   "COUP ACOUP,OFF"};
        for (int n = 1; n <= st.channels; ++n) {
            const std::string p = "C" + ch(n);
            c.push_back(p + ":BTWV STATE,OFF");
            c.push_back(p + ":SWWV STATE,OFF");
            c.push_back(p + ":MDWV STATE,OFF");
            c.push_back(p + ":OUTP LOAD," + load_word(st.load, "HZ", "50"));
        }
        c.push_back(st.reference == reference_clock::internal ? "ROSC INT" : "ROSC EXT");
        if (st.reference_output) c.push_back("ROSC 10MOUT,ON");
        return c;
    }
    std::vector<std::string> phase_lock_commands() const override {
        return {"MODE PHASELOCKED", "MODE PHASE-LOCKED"};
    }
    std::optional<std::string> phase_lock_query() const override { return "MODE?"; }
    bool phase_locked(std::string_view r) const override {
        std::string u = upper(trim(r));
        if (u.rfind("MODE ", 0) == 0) u.erase(0, 5);
        return u == "PHASELOCKED" || u == "PHASE-LOCKED";
    }
    std::vector<state_check> setup_checks(const instrument_setup& st) const override {
        const bool internal = st.reference == reference_clock::internal;
        const bool out = st.reference_output;
        return {{"ROSC?", [internal, out](std::string_view r) -> std::optional<std::string> {
                     const std::string u = upper(trim(r));
                     if (u.find(internal ? "INT" : "EXT") != std::string::npos &&
                         (!out || u.find("10MOUT,ON") != std::string::npos))
                         return std::nullopt;
                     return "reference clock reads back as '" + std::string(trim(r)) +
                            "', expected " + (internal ? "INT" : "EXT") +
                            (out ? " with 10MOUT,ON" : "");
                 }}};
    }
    std::vector<std::string> configure(int n, const sine_setting& s) const override {
        return {"C" + ch(n) + ":BSWV WVTP,SINE,FRQ," + format_scpi_number(s.frequency_hz) +
                ",AMP," + format_scpi_number(s.amplitude_vpp) + ",OFST," +
                format_scpi_number(s.offset_v) + ",PHSE," +
                format_scpi_number(generator_phase_deg(s.phase_rad, phase_sign()))};
    }
    std::vector<state_check> channel_checks(int n, const sine_setting& s,
                                            output_load load) const override {
        const std::string want_load = load == output_load::high_z ? "HZ" : "50";
        return {
            {"C" + ch(n) + ":BSWV?",
             [s](std::string_view r) -> std::optional<std::string> {
                 const auto bad = siglent_bswv_mismatches(r, s);
                 if (bad.empty()) return std::nullopt;
                 std::string m;
                 for (const auto& b : bad)
                     m += (m.empty() ? "" : "; ") + b;
                 return m;
             }},
            {"C" + ch(n) + ":OUTP?", [want_load](std::string_view r) -> std::optional<std::string> {
                 // "C1:OUTP ON,LOAD,HZ,PLRT,NOR"
                 std::string body(trim(r));
                 if (const auto sp = body.find(' '); sp != std::string::npos) body.erase(0, sp + 1);
                 const std::string u = upper(body);
                 std::vector<std::string> bad;
                 if (u.rfind("ON", 0) != 0) bad.push_back("output is not on");
                 const auto kv = parse_siglent_pairs("X " + body.substr(body.find(',') + 1));
                 const auto it = kv.find("LOAD");
                 if (it == kv.end() || upper(it->second) != want_load)
                     bad.push_back("output load is " +
                                   (it == kv.end() ? std::string("missing") : it->second) +
                                   ", expected " + want_load);
                 if (bad.empty()) return std::nullopt;
                 return "'" + std::string(trim(r)) + "': " + bad.front() +
                        (bad.size() > 1 ? "; " + bad[1] : "");
             }}};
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
    // Datasheets: Keysight 33500B Series (5991-0692EN) and 33600A Series
    // (5992-0189EN) "sine ... 1 uHz to 20/30 MHz", "80/120 MHz", phase
    // resolution 0.001 deg; Rigol DG1000Z datasheet (DSB09100-1110): 25, 30,
    // 60 MHz sine; Siglent SDG1000X / SDG2000X / SDG6000X datasheets: 30/60,
    // 40/80/120, 200/350/500 MHz sine. Phase resolution 0.1 deg for the Rigol
    // and Siglent models.
    struct row {
        const char* model;
        double max_hz;
        double phase_res;
    };
    static const row keysight[] = {
        {"33509B", 20e6, 0.001}, {"33510B", 20e6, 0.001},  {"33511B", 20e6, 0.001},
        {"33512B", 20e6, 0.001}, {"33519B", 30e6, 0.001},  {"33520B", 30e6, 0.001},
        {"33521B", 30e6, 0.001}, {"33522B", 30e6, 0.001},  {"33611A", 80e6, 0.001},
        {"33612A", 80e6, 0.001}, {"33621A", 120e6, 0.001}, {"33622A", 120e6, 0.001},
        {"33521A", 30e6, 0.001}, {"33522A", 30e6, 0.001}};
    static const row rigol[] = {
        {"DG1022Z", 25e6, 0.1}, {"DG1032Z", 30e6, 0.1}, {"DG1062Z", 60e6, 0.1}};
    static const row siglent[] = {{"SDG1032X", 30e6, 0.1},  {"SDG1062X", 60e6, 0.1},
                                  {"SDG2042X", 40e6, 0.1},  {"SDG2082X", 80e6, 0.1},
                                  {"SDG2122X", 120e6, 0.1}, {"SDG6022X", 200e6, 0.1},
                                  {"SDG6032X", 350e6, 0.1}, {"SDG6052X", 500e6, 0.1}};
    std::span<const row> t = keysight;
    if (f == generator_family::rigol_dg1000z) t = rigol;
    if (f == generator_family::siglent_sdg) t = siglent;
    const std::string m = upper(trim(id.model));
    for (const auto& r : t)
        if (m == r.model) return {r.model, r.max_hz, r.phase_res};
    model_limits worst{"unknown model '" + id.model + "' (assumed the family's lowest limits)",
                       t.front().max_hz, t.front().phase_res};
    for (const auto& r : t) {
        worst.max_sine_hz = std::min(worst.max_sine_hz, r.max_hz);
        worst.phase_resolution_deg = std::max(worst.phase_resolution_deg, r.phase_res);
    }
    return worst;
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
