// The generator driver against the emulated instrument, through the real
// USBTMC session: identification, configuration, read-back and error-queue
// checks, and every injected fault ending in its own error. Timeouts are a
// few milliseconds; the emulator never blocks.
#include <doctest/doctest.h>

#include <dtof/core/constants.hpp>
#include <dtof/core/error.hpp>
#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/signal_generator.hpp>
#include <dtof/drivers/usbtmc_device.hpp>

#include <cmath>
#include <memory>
#include <string>

using namespace dtof::drivers;

namespace {

constexpr double T = 1.5e-3;
constexpr double f_g = 45000.0 / T; // 30 MHz
constexpr double f_h = 45001.0 / T;

usbtmc_options fast() {
    usbtmc_options o;
    o.timeout = milliseconds(3);
    o.status_poll_interval = milliseconds(0);
    o.max_status_polls = 4;
    return o;
}

struct rig {
    emulated_generator emu;
    usbtmc_device tmc;
    explicit rig(generator_family f, emulator_faults faults = {})
        : emu(f, 2, std::move(faults)), tmc(emu, {}, fast()) {}
};

std::vector<channel_program> subframe(double sensor_hz, double psi) {
    return {{1, {f_g, 2.0, 0.5, 0.0}}, {2, {sensor_hz, 1.0, 0.0, psi}}};
}

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

} // namespace

TEST_CASE("identification picks the dialect of each emulated instrument") {
    for (auto f : {generator_family::keysight_trueform, generator_family::rigol_dg1000z,
                   generator_family::siglent_sdg}) {
        rig r(f);
        signal_generator gen(r.tmc);
        CHECK(gen.dialect().family() == f);
        CHECK_FALSE(gen.identity().model.empty());
        CHECK(r.emu.queued_errors() == 0);
    }
}

TEST_CASE("a subframe is programmed, read back and phase-synced") {
    for (auto f : {generator_family::keysight_trueform, generator_family::rigol_dg1000z,
                   generator_family::siglent_sdg}) {
        CAPTURE(f.name());
        rig r(f);
        signal_generator gen(r.tmc);
        const auto p = subframe(f_h, dtof::pi / 2);
        gen.program(p, T);
        gen.sync_phase();
        CHECK(r.emu.channel(1).frequency_hz == doctest::Approx(30e6).epsilon(1e-14));
        CHECK(r.emu.channel(2).frequency_hz == doctest::Approx(30000666.666667).epsilon(1e-14));
        CHECK(r.emu.channel(1).phase_deg == doctest::Approx(90.0));
        CHECK(r.emu.channel(2).phase_deg == doctest::Approx(180.0));
        CHECK(r.emu.channel(1).amplitude_vpp == doctest::Approx(2.0));
        CHECK(r.emu.channel(1).offset_v == doctest::Approx(0.5));
        CHECK(r.emu.channel(1).output);
        CHECK(r.emu.channel(2).output);
        CHECK(r.emu.phase_syncs() == 1);
        CHECK(r.emu.queued_errors() == 0);
        // A second subframe: homodyne at psi = 0.
        gen.program(subframe(f_g, 0.0), T);
        CHECK(r.emu.channel(2).frequency_hz == doctest::Approx(30e6));
        CHECK(r.emu.channel(2).phase_deg == doctest::Approx(90.0));
    }
}

TEST_CASE("a frequency that is not n / T is refused before anything is sent") {
    rig r(generator_family::keysight_trueform);
    signal_generator gen(r.tmc);
    const auto before = r.emu.commands().size();
    CHECK_THROWS_AS(gen.program(subframe(f_g + 10.0, 0.0), T), dtof::plan_error);
    CHECK(r.emu.commands().size() == before);
}

TEST_CASE("read-back: within 1 ppb of f T passes, beyond fails") {
    // Tolerance 1e-9 * 45001 periods = 4.5e-5 periods = 0.03 Hz at T = 1.5 ms.
    emulator_faults small;
    small.frequency_offset_hz = 0.01;
    small.frequency_offset_channel = 2;
    rig ok(generator_family::keysight_trueform, small);
    signal_generator g1(ok.tmc);
    CHECK_NOTHROW(g1.program(subframe(f_h, 0.0), T));

    emulator_faults big;
    big.frequency_offset_hz = 0.1;
    big.frequency_offset_channel = 2;
    rig bad(generator_family::keysight_trueform, big);
    signal_generator g2(bad.tmc);
    try {
        g2.program(subframe(f_h, 0.0), T);
        FAIL("mismatch accepted");
    } catch (const readback_mismatch& e) {
        CHECK(contains(e.what(), "channel 2"));
        CHECK(contains(e.what(), "45001"));
    }
}

TEST_CASE("read-back printed with 7 digits is judged to its printed resolution") {
    // The DG1000Z prints 3.000067E+07: +-5 Hz. 1 Hz passes, 100 Hz does not.
    emulator_faults a;
    a.frequency_offset_hz = 1.0;
    rig r1(generator_family::rigol_dg1000z, a);
    signal_generator g1(r1.tmc);
    CHECK_NOTHROW(g1.program(subframe(f_h, 0.0), T));
    emulator_faults b;
    b.frequency_offset_hz = 100.0;
    rig r2(generator_family::rigol_dg1000z, b);
    signal_generator g2(r2.tmc);
    CHECK_THROWS_AS(g2.program(subframe(f_h, 0.0), T), readback_mismatch);
}

TEST_CASE("a queued instrument error is an error") {
    emulator_faults f;
    f.reject_header = "SOUR2:FREQ";
    rig r(generator_family::keysight_trueform, f);
    signal_generator gen(r.tmc);
    try {
        gen.program(subframe(f_h, 0.0), T);
        FAIL("error queue ignored");
    } catch (const readback_mismatch&) {
        FAIL("the queued error must be reported before the read-back");
    } catch (const instrument_error& e) {
        CHECK(contains(e.what(), "-222,\"Data out of range\""));
        CHECK(contains(e.what(), "channel 2"));
    }
    // An unknown command queues -113, reported by the next check.
    gen.send("SOUR1:BOGUS 1");
    try {
        gen.check_errors("a test command");
        FAIL("no error");
    } catch (const instrument_error& e) {
        CHECK(contains(e.what(), "-113,\"Undefined header\""));
    }
    CHECK_NOTHROW(gen.check_errors("an empty queue"));
}

TEST_CASE("Siglent: no error queue, so a rejected setting shows in the state read-back") {
    emulator_faults f;
    f.reject_header = "C1:BSWV";
    rig r(generator_family::siglent_sdg, f);
    signal_generator gen(r.tmc);
    CHECK_THROWS_AS(gen.program(subframe(f_h, 0.0), T), readback_mismatch);
}

TEST_CASE("injected faults end in their own errors") {
    SUBCASE("timeout: the read is aborted and timeout_error thrown") {
        rig r(generator_family::keysight_trueform);
        signal_generator gen(r.tmc);
        r.emu.faults().timeout_at = r.emu.bulk_in_count() + 1;
        CHECK_THROWS_AS(gen.ask("SOUR1:FREQ?"), timeout_error);
        CHECK(r.emu.aborts() == 1);
        // The session recovers: the next query is answered.
        CHECK(gen.read_back(1).frequency_hz.value == doctest::Approx(1000.0));
    }
    SUBCASE("short read") {
        rig r(generator_family::keysight_trueform);
        r.emu.faults().short_read_at = 1;
        try {
            signal_generator gen(r.tmc);
            FAIL("short read accepted");
        } catch (const usbtmc_error& e) {
            CHECK(e.reason() == usbtmc_error::kind::short_payload);
        }
    }
    SUBCASE("wrong bTag") {
        rig r(generator_family::rigol_dg1000z);
        r.emu.faults().wrong_btag_at = 1;
        try {
            signal_generator gen(r.tmc);
            FAIL("wrong bTag accepted");
        } catch (const usbtmc_error& e) {
            CHECK(e.reason() == usbtmc_error::kind::btag_mismatch);
        }
    }
    SUBCASE("device lost in the middle") {
        rig r(generator_family::keysight_trueform);
        signal_generator gen(r.tmc);
        gen.program(subframe(f_h, 0.0), T);
        r.emu.faults().lost_at = 1; // from the next transfer on
        CHECK_THROWS_AS(gen.program(subframe(f_g, 0.0), T), device_lost);
        CHECK_THROWS_AS(gen.sync_phase(), device_lost);
        CHECK_THROWS_AS(r.tmc.clear(), device_lost);
    }
    SUBCASE("a clear that never completes") {
        rig r(generator_family::keysight_trueform);
        r.emu.faults().clear_stays_pending = true;
        try {
            r.tmc.clear();
            FAIL("no error");
        } catch (const usbtmc_error& e) {
            CHECK(e.reason() == usbtmc_error::kind::still_pending);
        }
    }
}

TEST_CASE("device clear and capabilities through the emulator") {
    rig r(generator_family::keysight_trueform);
    r.tmc.clear();
    CHECK(r.emu.clears() == 1);
    CHECK(r.tmc.get_capabilities().bcd_usbtmc == 0x0100);
}

TEST_CASE("the emulator understands long forms and answers like the instrument") {
    rig r(generator_family::keysight_trueform);
    r.tmc.write("SOURCE2:FREQUENCY 1234.5;:SOUR2:PHASE 45");
    CHECK(r.emu.channel(2).frequency_hz == 1234.5);
    CHECK(r.emu.channel(2).phase_deg == 45.0);
    CHECK(r.tmc.query("SOUR2:FREQ?") == "+1.23450000000000E+03");
    CHECK(r.tmc.query("SYST:ERR?") == "+0,\"No error\"");
    r.tmc.write("SOUR3:FREQ 1");
    CHECK(r.tmc.query("SYST:ERR?") == "-114,\"Header suffix out of range\"");
    rig g(generator_family::rigol_dg1000z);
    g.tmc.write(":SOUR1:APPL:SIN 1000,1,0,400");
    CHECK(g.tmc.query(":SYST:ERR?") == "-222,\"Data out of range\"");
}
