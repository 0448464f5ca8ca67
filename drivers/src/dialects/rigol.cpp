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

/// DG1ddd followed by Z: DG1022Z, DG1032Z, DG1062Z (and "DG1000Z", the series).
bool rigol_model(std::string_view m) {
    return m.size() == 7 && m.substr(0, 3) == "DG1" &&
           std::all_of(m.begin() + 3, m.begin() + 6, [](char c) { return c >= '0' && c <= '9'; }) &&
           m[6] == 'Z';
}

} // namespace

// Rigol DG1000Z datasheet (DSB09100-1110): 25, 30, 60 MHz sine; phase
// resolution 0.1 deg. The DG1000Z enumerates as 1AB1:0642 (pyvisa resource
// strings such as USB0::0x1AB1::0x0642::DG1ZA...::INSTR).
dialect_entry rigol_dialect_entry() {
    return {generator_family::rigol_dg1000z,
            "Rigol DG1000Z",
            {"RIGOL"},
            rigol_model,
            {0x1AB1},
            {{0x1AB1, 0x0642}},
            {{"DG1022Z", 25e6, 0.1}, {"DG1032Z", 30e6, 0.1}, {"DG1062Z", 60e6, 0.1}},
            [] { return std::unique_ptr<scpi_dialect>(std::make_unique<rigol_dialect>()); }};
}

} // namespace dtof::drivers
