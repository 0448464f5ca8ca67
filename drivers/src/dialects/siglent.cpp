#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <dtof/core/constants.hpp>

#include "dialect_text.hpp"
#include "dtof/drivers/dialect_registry.hpp"
#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

using namespace dialect_text;

namespace {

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

/// SDG...: the SDG X series (SDG1000X, SDG2000X, SDG6000X) and older SDGs.
bool siglent_model(std::string_view m) {
    return m.substr(0, 3) == "SDG";
}

} // namespace

// Siglent SDG1000X / SDG2000X / SDG6000X datasheets: 30/60, 40/80/120,
// 200/350/500 MHz sine; phase resolution 0.1 deg.
dialect_entry siglent_dialect_entry() {
    return {generator_family::siglent_sdg,
            "Siglent SDG X series",
            {"SIGLENT"},
            siglent_model,
            {0xF4EC, 0xF4ED},
            {},
            {{"SDG1032X", 30e6, 0.1},
             {"SDG1062X", 60e6, 0.1},
             {"SDG2042X", 40e6, 0.1},
             {"SDG2082X", 80e6, 0.1},
             {"SDG2122X", 120e6, 0.1},
             {"SDG6022X", 200e6, 0.1},
             {"SDG6032X", 350e6, 0.1},
             {"SDG6052X", 500e6, 0.1}},
            [] { return std::unique_ptr<scpi_dialect>(std::make_unique<siglent_dialect>()); }};
}

} // namespace dtof::drivers
