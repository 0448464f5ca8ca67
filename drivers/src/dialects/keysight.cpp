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

/// 335xx / 336xx: the Trueform 33500B and 33600A (also Agilent 33521A, 33522A).
bool keysight_model(std::string_view m) {
    if (m.size() < 5 || (m.substr(0, 3) != "335" && m.substr(0, 3) != "336")) return false;
    return std::all_of(m.begin(), m.begin() + 5, [](char c) { return c >= '0' && c <= '9'; });
}

} // namespace

// Datasheets: Keysight 33500B Series (5991-0692EN) and 33600A Series
// (5992-0189EN) "sine ... 1 uHz to 20/30 MHz", "80/120 MHz", phase
// resolution 0.001 deg.
dialect_entry keysight_dialect_entry() {
    return {generator_family::keysight_trueform,
            "Keysight/Agilent 33500B and 33600A",
            {"KEYSIGHT", "AGILENT"},
            keysight_model,
            {0x0957},
            {},
            {{"33509B", 20e6, 0.001},
             {"33510B", 20e6, 0.001},
             {"33511B", 20e6, 0.001},
             {"33512B", 20e6, 0.001},
             {"33519B", 30e6, 0.001},
             {"33520B", 30e6, 0.001},
             {"33521B", 30e6, 0.001},
             {"33522B", 30e6, 0.001},
             {"33611A", 80e6, 0.001},
             {"33612A", 80e6, 0.001},
             {"33621A", 120e6, 0.001},
             {"33622A", 120e6, 0.001},
             {"33521A", 30e6, 0.001},
             {"33522A", 30e6, 0.001}},
            [] { return std::unique_ptr<scpi_dialect>(std::make_unique<keysight_dialect>()); }};
}

} // namespace dtof::drivers
