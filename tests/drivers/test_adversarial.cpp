// The generator driver against an emulated instrument that behaves the way
// real ones were reported to: responses split at wMaxPacketSize, padding
// instead of zero-length packets, model limits and phase resolution, the
// firmware's spelling of a mode, state left over from a previous user, and
// what *RST does and does not reset. Each behaviour is switched on per test.
#include <doctest/doctest.h>

#include <algorithm>
#include <string>

#include <dtof/core/constants.hpp>
#include <dtof/core/error.hpp>
#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/signal_generator.hpp>
#include <dtof/drivers/usbtmc_device.hpp>

using namespace dtof::drivers;

namespace {

constexpr double T = 1.5e-3;
constexpr double f_g = 45000.0 / T; // 30 MHz
constexpr double f_h = 45001.0 / T; // 30.000666 MHz

usbtmc_options fast() {
    usbtmc_options o;
    o.timeout = milliseconds(3);
    o.trailer_timeout = milliseconds(1);
    o.drain_timeout = milliseconds(1);
    o.status_poll_interval = milliseconds(0);
    o.max_status_polls = 4;
    return o;
}

struct rig {
    emulated_generator emu;
    usbtmc_device tmc;
    rig(generator_family f, emulator_behaviour b, emulator_faults faults = {})
        : emu(f, 2, std::move(faults), std::move(b)), tmc(emu, {}, fast()) {}
};

std::vector<channel_program> subframe(double light_hz, double sensor_hz, double psi) {
    return {{1, {light_hz, 2.0, 0.5, 0.0}}, {2, {sensor_hz, 1.0, 0.0, psi}}};
}

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

std::ptrdiff_t index_of(const std::vector<std::string>& log, const std::string& c) {
    const auto it = std::find(log.begin(), log.end(), c);
    return it == log.end() ? -1 : it - log.begin();
}

const generator_family families[] = {generator_family::keysight_trueform,
                                     generator_family::rigol_dg1000z,
                                     generator_family::siglent_sdg};

} // namespace

TEST_CASE("every family works with responses split at wMaxPacketSize and padded") {
    for (auto f : families)
        for (bool pad : {false, true})
            for (std::size_t mps : {std::size_t{64}, std::size_t{512}}) {
                CAPTURE(f.name());
                CAPTURE(pad);
                CAPTURE(mps);
                emulator_behaviour b;
                b.split_at_packet = true;
                b.pad_instead_of_zlp = pad;
                b.max_packet_size = mps;
                rig r(f, b);
                signal_generator gen(r.tmc);
                gen.program(subframe(f_g, f_h, dtof::pi / 2), T);
                gen.sync_phase();
                CHECK(r.emu.channel(2).frequency_hz ==
                      doctest::Approx(30000666.666667).epsilon(1e-14));
                CHECK(r.emu.phase_syncs() == 1);
                CHECK(r.emu.aborts() == 0);
                CHECK(r.emu.clears() == 0);
            }
}

TEST_CASE("a response longer than one packet is read over several bulk-IN reads") {
    emulator_behaviour b;
    b.split_at_packet = true;
    b.model = "DG1032Z";
    rig r(generator_family::rigol_dg1000z, b);
    const std::string idn = r.tmc.query("*IDN?");
    REQUIRE(idn.size() + 1 == 51); // header + 51 bytes: one packet
    const int before = r.emu.bulk_in_count();
    // Two answers in one response: 12 + 102 bytes, a full packet and the rest.
    CHECK(r.tmc.query("*IDN?;*IDN?") == idn + "\n" + idn);
    CHECK(r.emu.bulk_in_count() - before == 2);
}

TEST_CASE("a plan beyond the model's sine limit is refused before anything is sent") {
    for (const char* model : {"33521B", "33522B"}) {
        emulator_behaviour b;
        b.model = model;
        rig r(generator_family::keysight_trueform, b);
        signal_generator gen(r.tmc);
        const auto before = r.emu.commands().size();
        try {
            gen.program(subframe(f_g, f_h, 0.0), T);
            FAIL("accepted");
        } catch (const dtof::plan_error& e) {
            CHECK(contains(e.what(), "30 MHz"));
            CHECK(contains(e.what(), model));
            CHECK(contains(e.what(), "channel 2"));
        }
        CHECK(r.emu.commands().size() == before);
        // 30 MHz exactly is within the limit.
        CHECK_NOTHROW(gen.program(subframe(f_g, f_g, 0.0), T));
    }
    for (auto [f, model] : {std::pair{generator_family::rigol_dg1000z, "DG1022Z"},
                            std::pair{generator_family::rigol_dg1000z, "DG1032Z"},
                            std::pair{generator_family::siglent_sdg, "SDG1032X"}}) {
        emulator_behaviour b;
        b.model = model;
        rig r(f, b);
        signal_generator gen(r.tmc);
        CHECK_THROWS_AS(gen.program(subframe(f_g, f_h, 0.0), T), dtof::plan_error);
    }
}

TEST_CASE("the emulated instrument enforces its limit itself") {
    // What a 33522B does with a frequency beyond its range (Trueform guide,
    // error -222 "Data out of range"): the driver's plan check is not all
    // that stands in the way.
    emulator_behaviour b;
    b.model = "33522B";
    rig r(generator_family::keysight_trueform, b);
    r.tmc.write("SOUR2:FREQ 30000666.666667");
    CHECK(contains(r.tmc.query("SYST:ERR?"), "-222"));
    CHECK(r.emu.channel(2).frequency_hz == 30e6);
}

TEST_CASE("phase resolution: the read-back tolerance follows the model's step") {
    // psi = pi/2 + 0.04 deg: the DG1000Z keeps 180.0 (0.1 deg steps) and
    // that is not a mismatch; on a Trueform (0.001 deg) it is kept exactly.
    const double psi = dtof::pi / 2 + 0.04 * dtof::pi / 180;
    {
        rig r(generator_family::rigol_dg1000z, {});
        signal_generator gen(r.tmc);
        CHECK_NOTHROW(gen.program(subframe(f_g, f_h, psi), T));
        CHECK(r.emu.channel(2).phase_deg == doctest::Approx(180.0));
        CHECK(gen.limits().phase_resolution_deg == 0.1);
    }
    {
        rig r(generator_family::keysight_trueform, {});
        signal_generator gen(r.tmc);
        CHECK_NOTHROW(gen.program(subframe(f_g, f_h, psi), T));
        CHECK(r.emu.channel(2).phase_deg == doctest::Approx(180.04));
    }
}

TEST_CASE("Siglent: the phase-locked mode in the firmware's own spelling") {
    for (const char* spelling : {"PHASELOCKED", "PHASE-LOCKED"}) {
        CAPTURE(spelling);
        emulator_behaviour b;
        b.siglent_mode_spelling = spelling;
        rig r(generator_family::siglent_sdg, b);
        signal_generator gen(r.tmc);
        CHECK(r.emu.phase_locked());
        CHECK(index_of(r.emu.commands(), std::string("MODE ") + spelling) >= 0);
        CHECK(r.tmc.query("MODE?") == std::string("MODE ") + spelling);
    }
}

TEST_CASE("Siglent: a firmware that takes neither spelling is an error, not a silent capture") {
    emulator_behaviour b;
    b.siglent_mode_spelling = "LOCKED";
    rig r(generator_family::siglent_sdg, b);
    try {
        signal_generator gen(r.tmc);
        FAIL("accepted");
    } catch (const readback_mismatch& e) {
        CHECK(contains(e.what(), "MODE INDEPENDENT"));
    }
}

TEST_CASE("state left by a previous user is reset before configuring") {
    for (auto f : families) {
        CAPTURE(f.name());
        emulator_behaviour b;
        b.leftover_state = true;
        rig r(f, b);
        signal_generator gen(r.tmc);
        gen.program(subframe(f_g, f_h, 0.0), T);
        for (int n : {1, 2}) {
            CHECK_FALSE(r.emu.channel(n).burst);
            CHECK_FALSE(r.emu.channel(n).sweep);
            CHECK_FALSE(r.emu.channel(n).modulation);
            CHECK(r.emu.channel(n).load_ohm == 0.0); // high impedance, the documented default
        }
        CHECK_FALSE(r.emu.coupled());
        CHECK_FALSE(r.emu.tracking());
        CHECK(r.emu.angle_unit() == "DEG");
        CHECK_FALSE(r.emu.external_reference());
    }
}

TEST_CASE("without *RST the setup alone still turns the leftover state off") {
    for (auto f : families) {
        CAPTURE(f.name());
        emulator_behaviour b;
        b.leftover_state = true;
        rig r(f, b);
        generator_options o;
        o.reset = false;
        signal_generator gen(r.tmc, o);
        CHECK(index_of(r.emu.commands(), "*RST") < 0);
        CHECK_FALSE(r.emu.channel(2).burst);
        CHECK(r.emu.channel(2).load_ohm == 0.0);
        CHECK_FALSE(r.emu.coupled());
    }
}

TEST_CASE("*RST keeps the error queue: the setup clears it with *CLS") {
    rig r(generator_family::keysight_trueform, {});
    r.tmc.write("BOGUS:COMMAND 1"); // a previous session's error
    r.tmc.write("*RST");
    CHECK(r.emu.queued_errors() == 1); // IEEE 488.2: *RST does not clear the queue
    const auto n = r.emu.commands().size();
    signal_generator gen(r.tmc);
    const std::vector<std::string> after(r.emu.commands().begin() + static_cast<long>(n),
                                         r.emu.commands().end());
    REQUIRE(after.size() > 3);
    CHECK(after[0] == "*IDN?");
    CHECK(after[1] == "*RST");
    CHECK(after[2] == "*CLS");
    CHECK(r.emu.queued_errors() == 0);
}

TEST_CASE("*RST does not change the reference clock: it is set explicitly") {
    rig r(generator_family::rigol_dg1000z, {});
    r.tmc.write(":SYST:ROSC:SOUR EXT");
    r.tmc.write("*RST");
    CHECK(r.emu.external_reference());
    signal_generator gen(r.tmc);
    CHECK_FALSE(r.emu.external_reference());
    CHECK(contains(gen.describe(), "reference internal"));
    generator_options o;
    o.reference = reference_clock::external;
    o.load = output_load::fifty_ohm;
    signal_generator ext(r.tmc, o);
    CHECK(r.emu.external_reference());
    CHECK(r.emu.channel(1).load_ohm == 50.0);
    CHECK(contains(ext.describe(), "reference external 10 MHz, load 50 ohm"));
}

TEST_CASE("*OPC? follows the phase sync, so the sync time is after the instrument acted") {
    for (auto f : families) {
        rig r(f, {});
        signal_generator gen(r.tmc);
        gen.program(subframe(f_g, f_h, 0.0), T);
        const auto n = r.emu.commands().size();
        gen.sync_phase();
        const std::vector<std::string> after(r.emu.commands().begin() + static_cast<long>(n),
                                             r.emu.commands().end());
        REQUIRE(after.size() >= 2);
        CHECK(after[1] == "*OPC?");
    }
}

TEST_CASE("read-back finds a wrong load, amplitude or output state") {
    SUBCASE("Siglent (no error queue): the rejected load shows in C2:OUTP?") {
        emulator_faults f;
        f.reject_header = "C2:OUTP";
        rig r(generator_family::siglent_sdg, {}, f);
        generator_options o;
        o.load = output_load::fifty_ohm;
        try {
            signal_generator gen(r.tmc, o);
            gen.program(subframe(f_g, f_h, 0.0), T);
            FAIL("accepted");
        } catch (const readback_mismatch& e) {
            CHECK(contains(e.what(), "C2:OUTP?"));
            CHECK(contains(e.what(), "expected 50"));
        }
    }
    SUBCASE("Keysight: a refused load is a queued error at setup") {
        emulator_faults f;
        f.reject_header = "OUTP2:LOAD";
        rig r(generator_family::keysight_trueform, {}, f);
        try {
            signal_generator gen(r.tmc);
            FAIL("accepted");
        } catch (const instrument_error& e) {
            CHECK(contains(e.what(), "-222"));
            CHECK(contains(e.what(), "setup"));
        }
    }
}

TEST_CASE("a timed-out bulk OUT is aborted and the session goes on") {
    rig r(generator_family::keysight_trueform, {});
    signal_generator gen(r.tmc);
    r.emu.faults().bulk_out_timeout_at = r.emu.bulk_out_count() + 1;
    CHECK_THROWS_AS(gen.send("SOUR1:FREQ 1000"), timeout_error);
    CHECK(r.emu.bulk_out_aborts() == 1);
    CHECK_NOTHROW(gen.program(subframe(f_g, f_h, 0.0), T));
}

TEST_CASE("Siglent: the 10 MHz reference output is switched on when asked") {
    rig r(generator_family::siglent_sdg, {});
    generator_options o;
    o.reference_output = true;
    signal_generator gen(r.tmc, o);
    CHECK(r.emu.reference_output());
    CHECK(index_of(r.emu.commands(), "ROSC 10MOUT,ON") >= 0);
}

TEST_CASE("an unknown model gets the family's lowest limit unless the options set one") {
    emulator_behaviour b;
    b.model = "33599Z"; // not in the table
    rig r(generator_family::keysight_trueform, b);
    signal_generator gen(r.tmc);
    CHECK(gen.limits().max_sine_hz == 20e6);
    CHECK(contains(gen.limits().model, "unknown"));
    generator_options o;
    o.max_sine_hz = 60e6;
    signal_generator mine(r.tmc, o);
    CHECK(mine.limits().max_sine_hz == 60e6);
}
