// SCPI strings of one full two-channel configuration per dialect, written out
// by hand from the vendors' manuals:
//   Keysight Trueform (33500B/33600A) Operating and Service Guide, SCPI
//     reference: *RST, *CLS, UNIT:ANGLe, [SOURce[1|2]:]FREQuency:COUPle,
//     VOLTage:COUPle, TRACk, BURSt:STATe, SWEep:STATe, AM|FM|PM|FSKey:STATe,
//     VOLTage:UNIT, OUTPut[1|2]:LOAD {<ohms>|INFinity}, ROSCillator:SOURce[:AUTO];
//   RIGOL DG1000Z Programming Guide PGB09103-1110: :COUPling[:STATe],
//     [:SOURce<n>]:BURSt[:STATe], :SWEep:STATe, :MOD[:STATe], :VOLTage:UNIT,
//     :OUTPut<n>:LOAD, :SYSTem:ROSCillator:SOURce;
//   Siglent SDG Programming Guide PG02_E05C: COUPling, <ch>:BTWV, <ch>:SWWV,
//     <ch>:MDWV STATE,OFF, <ch>:OUTPut LOAD,<HZ|50>, ROSCillator, MODE.
// The configuration: T = 1.5 ms, f_g = 30 MHz (k = 45000) at 2 Vpp, 0.5 V
// offset, psi = 0; f_h = 45001 / T = 30000666.666... Hz at 1 Vpp, psi = pi/2.
#include <doctest/doctest.h>

#include <dtof/core/constants.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/scpi_dialect.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace dtof::drivers;
using strings = std::vector<std::string>;

namespace {
const sine_setting light{30e6, 2.0, 0.5, 0.0};
const sine_setting sensor{45001.0 / 1.5e-3, 1.0, 0.0, dtof::pi / 2};

strings full(const scpi_dialect& d, instrument_setup st = {}) {
    strings all = d.reset();
    for (auto& c : d.setup(st))
        all.push_back(c);
    for (auto& c : d.phase_lock_commands())
        all.push_back(c);
    for (auto& s : d.configure(1, light))
        all.push_back(s);
    for (auto& s : d.configure(2, sensor))
        all.push_back(s);
    for (auto& s : d.output_on(1))
        all.push_back(s);
    for (auto& s : d.output_on(2))
        all.push_back(s);
    for (auto& s : d.phase_sync())
        all.push_back(s);
    all.push_back(d.frequency_query(2));
    all.push_back(d.phase_query(2));
    all.push_back(d.error_query().value_or("(none)"));
    return all;
}
} // namespace

TEST_CASE("Keysight 33500B/33600A configuration") {
    const strings expected = {"*RST",
                              "*CLS",
                              "UNIT:ANGL DEG",
                              "SOUR1:FREQ:COUP OFF",
                              "SOUR1:VOLT:COUP OFF",
                              "SOUR1:TRAC OFF",
                              "SOUR1:BURS:STAT OFF",
                              "SOUR1:SWE:STAT OFF",
                              "SOUR1:AM:STAT OFF",
                              "SOUR1:FM:STAT OFF",
                              "SOUR1:PM:STAT OFF",
                              "SOUR1:FSK:STAT OFF",
                              "SOUR1:VOLT:UNIT VPP",
                              "OUTP1:LOAD INF",
                              "SOUR2:BURS:STAT OFF",
                              "SOUR2:SWE:STAT OFF",
                              "SOUR2:AM:STAT OFF",
                              "SOUR2:FM:STAT OFF",
                              "SOUR2:PM:STAT OFF",
                              "SOUR2:FSK:STAT OFF",
                              "SOUR2:VOLT:UNIT VPP",
                              "OUTP2:LOAD INF",
                              "ROSC:SOUR:AUTO OFF",
                              "ROSC:SOUR INT",
                              "SOUR1:FUNC SIN",
                              "SOUR1:FREQ 30000000",
                              "SOUR1:VOLT 2",
                              "SOUR1:VOLT:OFFS 0.5",
                              "SOUR1:PHAS 90",
                              "SOUR2:FUNC SIN",
                              "SOUR2:FREQ 30000666.666667",
                              "SOUR2:VOLT 1",
                              "SOUR2:VOLT:OFFS 0",
                              "SOUR2:PHAS 180",
                              "OUTP1 ON",
                              "OUTP2 ON",
                              "SOUR1:PHAS:SYNC",
                              "SOUR2:FREQ?",
                              "SOUR2:PHAS?",
                              "SYST:ERR?"};
    CHECK(full(*make_keysight_dialect()) == expected);
}

TEST_CASE("Rigol DG1000Z configuration") {
    const strings expected = {"*RST",
                              "*CLS",
                              ":COUP OFF",
                              ":SOUR1:BURS OFF",
                              ":SOUR1:SWE:STAT OFF",
                              ":SOUR1:MOD OFF",
                              ":SOUR1:VOLT:UNIT VPP",
                              ":OUTP1:LOAD INF",
                              ":SOUR2:BURS OFF",
                              ":SOUR2:SWE:STAT OFF",
                              ":SOUR2:MOD OFF",
                              ":SOUR2:VOLT:UNIT VPP",
                              ":OUTP2:LOAD INF",
                              ":SYST:ROSC:SOUR INT",
                              ":SOUR1:APPL:SIN 30000000,2,0.5,90",
                              ":SOUR2:APPL:SIN 30000666.666667,1,0,180",
                              ":OUTP1 ON",
                              ":OUTP2 ON",
                              ":SOUR1:PHAS:INIT",
                              ":SOUR2:FREQ?",
                              ":SOUR2:PHAS?",
                              ":SYST:ERR?"};
    CHECK(full(*make_rigol_dialect()) == expected);
}

TEST_CASE("Siglent SDG configuration") {
    const strings expected = {"*RST",
                              "*CLS",
                              "COUP TRACE,OFF",
                              "COUP FCOUP,OFF",
                              "COUP PCOUP,OFF",
                              "COUP ACOUP,OFF",
                              "C1:BTWV STATE,OFF",
                              "C1:SWWV STATE,OFF",
                              "C1:MDWV STATE,OFF",
                              "C1:OUTP LOAD,HZ",
                              "C2:BTWV STATE,OFF",
                              "C2:SWWV STATE,OFF",
                              "C2:MDWV STATE,OFF",
                              "C2:OUTP LOAD,HZ",
                              "ROSC INT",
                              "MODE PHASELOCKED",
                              "MODE PHASE-LOCKED",
                              "C1:BSWV WVTP,SINE,FRQ,30000000,AMP,2,OFST,0.5,PHSE,90",
                              "C2:BSWV WVTP,SINE,FRQ,30000666.666667,AMP,1,OFST,0,PHSE,180",
                              "C1:OUTP ON",
                              "C2:OUTP ON",
                              "EQPHASE",
                              "C2:BSWV?",
                              "C2:BSWV?",
                              "(none)"};
    CHECK(full(*make_siglent_dialect()) == expected);
}

TEST_CASE("phase convention: generator sine phase = model cosine phase + 90 deg") {
    // sin(x + 90 deg) = cos(x): the illumination at psi = 0 is programmed at 90 deg.
    CHECK(generator_phase_deg(0.0) == doctest::Approx(90.0));
    CHECK(generator_phase_deg(dtof::pi) == doctest::Approx(270.0));
    CHECK(generator_phase_deg(-dtof::pi / 2) == doctest::Approx(0.0));
    CHECK(generator_phase_deg(3 * dtof::pi / 2) == doctest::Approx(0.0));
    CHECK(model_phase_rad(180.0) == doctest::Approx(dtof::pi / 2));
    CHECK(model_phase_rad(90.0) == doctest::Approx(0.0));
    // Independent check of the identity at a few instants.
    for (double x : {0.1, 1.3, 2.9})
        CHECK(std::sin(x + dtof::pi / 2) == doctest::Approx(std::cos(x)));
}

TEST_CASE("numbers: formatting and read-back resolution") {
    CHECK(format_scpi_number(30000666.666666668) == "30000666.666667");
    CHECK(format_scpi_number(0.5) == "0.5");
    CHECK(format_scpi_number(-0.0) == "0");
    CHECK(format_scpi_number(1e-7) == "0");
    const auto k = parse_scpi_number("+3.00006666666667E+07");
    CHECK(k.value == doctest::Approx(30000666.6666667).epsilon(1e-15));
    CHECK(k.resolution == doctest::Approx(0.5e-7));
    const auto r = parse_scpi_number("3.000067E+07");
    CHECK(r.value == 30000670.0);
    CHECK(r.resolution == doctest::Approx(5.0));
    const auto s = parse_scpi_number("30000666.6667HZ");
    CHECK(s.value == doctest::Approx(30000666.6667));
    CHECK(s.resolution == doctest::Approx(5e-5));
    CHECK(parse_scpi_number("-1V").value == -1.0);
    CHECK_THROWS_AS(parse_scpi_number("ERROR"), instrument_error);
    CHECK_THROWS_AS(parse_scpi_number(""), instrument_error);
}

TEST_CASE("identification picks the dialect from manufacturer and model") {
    CHECK(dialect_for(parse_idn("Agilent Technologies,33522B,MY57800256,5.00-1.19-2.00-58-00\n"))
              ->family() == generator_family::keysight_trueform);
    CHECK(dialect_for(parse_idn("Keysight Technologies,33622A,MY1,A.02"))->family() ==
          generator_family::keysight_trueform);
    CHECK(dialect_for(parse_idn("Rigol Technologies,DG1062Z,DG1ZA1,00.01.14"))->family() ==
          generator_family::rigol_dg1000z);
    CHECK(dialect_for(parse_idn("Siglent Technologies,SDG2042X,SDG2X1,2.01"))->family() ==
          generator_family::siglent_sdg);
    const auto old = parse_idn("*IDN SDG,SDG1025,SDG1XX,1.01.01.33,04-00");
    CHECK(old.manufacturer == "Siglent Technologies");
    CHECK(old.model == "SDG1025");
    CHECK_THROWS_AS(dialect_for(parse_idn("Tektronix,AFG3102,C1,1.0")), instrument_error);
    CHECK_THROWS_AS(dialect_for(parse_idn("Rigol Technologies,DS1104Z,DS1,00.04")),
                    instrument_error);
    CHECK_THROWS_AS(parse_idn("garbage"), instrument_error);
}

TEST_CASE("error queue entries") {
    const auto k = make_keysight_dialect();
    CHECK_FALSE(k->parse_error("+0,\"No error\"").has_value());
    CHECK_FALSE(k->parse_error("0,\"No error\"\n").has_value());
    CHECK(k->parse_error("-113,\"Undefined header\"").value() == "-113,\"Undefined header\"");
}

TEST_CASE("Siglent state read-back finds every difference") {
    const auto s = make_siglent_dialect();
    const std::string good = "C2:BSWV WVTP,SINE,FRQ,30000666.666667HZ,PERI,3.33326e-08S,AMP,1V,"
                             "AMPVRMS,0.353553Vrms,OFST,0V,HLEV,0.5V,LLEV,-0.5V,PHSE,180";
    CHECK(siglent_bswv_mismatches(good, sensor).empty());
    CHECK(s->parse_frequency(good).value == doctest::Approx(30000666.666667));
    CHECK(s->parse_phase_deg(good).value == doctest::Approx(180.0));
    const std::string bad = "C2:BSWV WVTP,SQUARE,FRQ,30000666.666667HZ,AMP,2V,OFST,0V,PHSE,180";
    CHECK(siglent_bswv_mismatches(bad, sensor).size() == 2);
    CHECK_THROWS_AS(s->parse_frequency("C2:BSWV WVTP,SINE"), instrument_error);
}

TEST_CASE("50 ohm load and the external 10 MHz reference, per dialect") {
    instrument_setup st;
    st.load = output_load::fifty_ohm;
    st.reference = reference_clock::external;
    const auto has = [](const strings& all, const std::string& c) {
        return std::find(all.begin(), all.end(), c) != all.end();
    };
    const auto k = full(*make_keysight_dialect(), st);
    CHECK(has(k, "OUTP1:LOAD 50"));
    CHECK(has(k, "OUTP2:LOAD 50"));
    CHECK(has(k, "ROSC:SOUR EXT"));
    const auto r = full(*make_rigol_dialect(), st);
    CHECK(has(r, ":OUTP2:LOAD 50"));
    CHECK(has(r, ":SYST:ROSC:SOUR EXT"));
    const auto g = full(*make_siglent_dialect(), st);
    CHECK(has(g, "C2:OUTP LOAD,50"));
    CHECK(has(g, "ROSC EXT"));
}

// The sign of the programmed phase is pinned: each guide calls the value the
// start phase, so a phase p gives sin(2 pi f t + p) after the sync (+1). If a
// first power-up shows the opposite (drivers/README.md), this constant and
// this test change together.
TEST_CASE("the phase sign of every dialect is +1 (the programmed phase advances the sine)") {
    for (auto f : {generator_family::keysight_trueform, generator_family::rigol_dg1000z,
                   generator_family::siglent_sdg})
        CHECK(make_dialect(f)->phase_sign() == +1);
    // A delaying instrument would be programmed at -(psi + 90 deg): 270 for psi = 0.
    CHECK(generator_phase_deg(0.0, -1) == doctest::Approx(270.0));
    CHECK(generator_phase_deg(dtof::pi / 2, -1) == doctest::Approx(180.0));
}

TEST_CASE("Siglent: either spelling of the phase-locked mode is accepted on read-back") {
    const auto s = make_siglent_dialect();
    CHECK(s->phase_lock_query().value() == "MODE?");
    CHECK(s->phase_locked("MODE PHASE-LOCKED"));
    CHECK(s->phase_locked("MODE PHASELOCKED\n"));
    CHECK_FALSE(s->phase_locked("MODE INDEPENDENT"));
}

// Sine limits from the datasheets (see limits_for): the models the issue
// names top out below 30.000666 MHz.
TEST_CASE("per-model limits: maximum sine frequency and phase resolution") {
    const auto lim = [](const char* idn, generator_family f) {
        return limits_for(parse_idn(idn), f);
    };
    const auto k = generator_family::keysight_trueform;
    const auto r = generator_family::rigol_dg1000z;
    const auto g = generator_family::siglent_sdg;
    CHECK(lim("Agilent Technologies,33522B,MY1,5.00", k).max_sine_hz == 30e6);
    CHECK(lim("Keysight Technologies,33521B,MY1,5.00", k).max_sine_hz == 30e6);
    CHECK(lim("Keysight Technologies,33622A,MY1,A.02", k).max_sine_hz == 120e6);
    CHECK(lim("Rigol Technologies,DG1022Z,DG1,00.01", r).max_sine_hz == 25e6);
    CHECK(lim("Rigol Technologies,DG1032Z,DG1,00.01", r).max_sine_hz == 30e6);
    CHECK(lim("Rigol Technologies,DG1062Z,DG1,00.01", r).max_sine_hz == 60e6);
    CHECK(lim("Siglent Technologies,SDG1032X,SDG1,1.01", g).max_sine_hz == 30e6);
    CHECK(lim("Siglent Technologies,SDG2122X,SDG2,2.01", g).max_sine_hz == 120e6);
    CHECK(lim("Keysight Technologies,33622A,MY1,A.02", k).phase_resolution_deg == 0.001);
    CHECK(lim("Rigol Technologies,DG1062Z,DG1,00.01", r).phase_resolution_deg == 0.1);
    const auto unknown = lim("Rigol Technologies,DG1099Z,DG1,00.01", r);
    CHECK(unknown.max_sine_hz == 25e6);
    CHECK(unknown.model.find("unknown") != std::string::npos);
    for (const char* idn : {"Keysight Technologies,33522B,MY1,5", "Rigol Technologies,DG1022Z,D,0",
                            "Rigol Technologies,DG1032Z,D,0", "Siglent Technologies,SDG1032X,S,1"})
        CHECK(limits_for(parse_idn(idn), dialect_for(parse_idn(idn))->family()).max_sine_hz <
              30000666.666667);
}
