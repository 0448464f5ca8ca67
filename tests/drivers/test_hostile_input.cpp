// Hostile instrument responses: each input here once overflowed, was read as
// something it is not, or let a wrong instrument state pass the read-back
// check. Each now fails with an error naming the problem. The fuzzers in
// tests/fuzz keep looking for more; what they find is added here.
#include <doctest/doctest.h>

#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/scpi_dialect.hpp>
#include <dtof/drivers/signal_generator.hpp>
#include <dtof/drivers/usbtmc_device.hpp>
#include <dtof/drivers/usbtmc_header.hpp>

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "scripted_transport.hpp"

using namespace dtof::drivers;
using bytes = std::vector<std::uint8_t>;

namespace {

constexpr double T = 1.5e-3;
constexpr double f_g = 45000.0 / T; // 30 MHz
constexpr double pi = 3.14159265358979323846;

std::string number_error(std::string_view text) {
    try {
        const auto v = parse_scpi_number(text);
        return "(accepted as " + std::to_string(v.value) + " +- " + std::to_string(v.resolution) +
               ")";
    } catch (const instrument_error& e) {
        return e.what();
    }
}

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

usbtmc_options fast() {
    usbtmc_options o;
    o.timeout = milliseconds(3);
    o.status_poll_interval = milliseconds(0);
    o.max_status_polls = 4;
    return o;
}

/// A port in front of the emulator that answers some queries itself, as a
/// broken or hostile instrument would.
struct rewriting_port : scpi_port {
    scpi_port& inner;
    std::map<std::string, std::string> answers;
    explicit rewriting_port(scpi_port& p) : inner(p) {}
    void write(std::string_view m) override { inner.write(m); }
    std::string read() override { return inner.read(); }
    std::string query(std::string_view m) override {
        const std::string reply = inner.query(m);
        const auto it = answers.find(std::string(m));
        return it == answers.end() ? reply : it->second;
    }
    std::string describe() const override { return "rewriting " + inner.describe(); }
};

/// What programming channel 1 at 30 MHz and 180 degrees (psi = pi / 2) ends in,
/// with the given read-back answers.
std::string program_with(generator_family f, std::map<std::string, std::string> answers) {
    emulated_generator emu(f, 2);
    usbtmc_device tmc(emu, {}, fast());
    rewriting_port port(tmc);
    signal_generator gen(port);
    port.answers = std::move(answers);
    const std::vector<channel_program> p{{1, {f_g, 2.0, 0.5, pi / 2}}};
    try {
        gen.program(p, T);
    } catch (const instrument_error& e) {
        return e.what();
    }
    return "(accepted)";
}

} // namespace

TEST_CASE("read-back numbers: the exponent cannot overflow") {
    // exponent - decimals once overflowed an int (UndefinedBehaviorSanitizer).
    for (const char* t :
         {"0.0E-2147483648", "1.5E+2147483647", "1E-99999999999999999999", "0.0E-1000", "1E100"}) {
        CAPTURE(t);
        CHECK(contains(number_error(t), "exponent out of range (at most 99 in magnitude)"));
    }
}

TEST_CASE("read-back numbers: only what an instrument prints is a number") {
    struct bad {
        const char* text;
        const char* why;
    };
    const bad cases[] = {
        {"0E400", "exponent out of range"},
        // Hex once read as 1 after the "A" was taken for a unit.
        {"0x1A", "'x1A' is neither an exponent nor a unit"},
        {"0x1e", "'x1e' is neither an exponent nor a unit"},
        {"30MHZ", "'MHZ' is neither an exponent nor a unit"},
        {"1A", "'A' is neither an exponent nor a unit"},
        {"1E", "'E' is neither an exponent nor a unit"},
        {"1.5E+", "'E+' is neither an exponent nor a unit"},
        {"INF", "no digits"},
        {"NAN", "no digits"},
        {"-", "no digits"},
        {".", "no digits"},
        {"1 000", "' 000' is neither"},
        {"1,5", "',5' is neither"},
        {"++1", "no digits"},
        {"0E5", "a zero with exponent 5"},
        {"0.0E+02", "a zero with exponent 2"},
        {"1234567890123456789012345", "25 digits, more than an instrument prints (24)"},
    };
    for (const auto& c : cases) {
        CAPTURE(c.text);
        const auto e = number_error(c.text);
        CHECK_MESSAGE(contains(e, "expected a number from the instrument, got '"), e);
        CHECK_MESSAGE(contains(e, c.why), e);
    }
    // What the supported instruments print still reads, to its resolution.
    struct good {
        const char* text;
        double value, resolution;
    };
    const good fine[] = {
        {"+3.00006666666667E+07", 30000666.6666667, 0.5e-7},
        {"3.000067E+07", 30000670.0, 5.0},
        {"30000666.666667HZ", 30000666.666667, 0.5e-6},
        {"3.33326e-08S", 3.33326e-08, 0.5e-13},
        {"0.353553Vrms", 0.353553, 0.5e-6},
        {"2Vpp", 2.0, 0.5},
        {"-1V", -1.0, 0.5},
        {"+9.90000000000000E+37", 9.9e37, 0.5e23},
        {"+0.00000000000000E+00", 0.0, 0.5e-14},
        {"0.000000E+00", 0.0, 0.5e-6},
        {"0", 0.0, 0.5},
        {"  180.0 \r\n", 180.0, 0.05},
    };
    for (const auto& g : fine) {
        CAPTURE(g.text);
        const auto v = parse_scpi_number(g.text);
        CHECK(v.value == doctest::Approx(g.value).epsilon(1e-15));
        CHECK(v.resolution == doctest::Approx(g.resolution).epsilon(1e-9));
    }
}

TEST_CASE("read-back: a wrong instrument state never passes") {
    // "0E400" once read as 0 with an unbounded resolution: the check then
    // took it as matching 30 MHz and 180 degrees.
    for (const char* answer : {"0E400", "0x1A", "1E"}) {
        CAPTURE(answer);
        const auto e = program_with(generator_family::keysight_trueform,
                                    {{"SOUR1:FREQ?", answer}, {"SOUR1:PHAS?", "+1.8E+02"}});
        CHECK_MESSAGE(
            contains(e, "expected a number from the instrument, got '" + std::string(answer) + "'"),
            e);
        const auto p = program_with(generator_family::keysight_trueform, {{"SOUR1:PHAS?", answer}});
        CHECK_MESSAGE(contains(p, "expected a number from the instrument"), p);
    }
    // Numbers printed so coarsely that any setting would match are refused.
    const auto coarse = program_with(generator_family::keysight_trueform,
                                     {{"SOUR1:FREQ?", "3E+07"}, {"SOUR1:PHAS?", "2E+02"}});
    CHECK_MESSAGE(contains(coarse, "frequency reads back as 30000000 Hz +- 5000000 Hz: printed "
                                   "too coarsely to check the setting"),
                  coarse);
    CHECK_MESSAGE(contains(coarse, "phase reads back as 200 deg +- 50 deg: printed too coarsely"),
                  coarse);
    // Siglent prints whole degrees and hertz: still checked, and still passing.
    CHECK(program_with(generator_family::siglent_sdg, {}) == "(accepted)");
    CHECK(program_with(generator_family::keysight_trueform, {}) == "(accepted)");
    CHECK(program_with(generator_family::rigol_dg1000z, {}) == "(accepted)");
}

TEST_CASE("USBTMC: reserved header bytes must be zero") {
    using k = usbtmc_error::kind;
    const bytes good = {0x02, 0x04, 0xFB, 0x00, 0x04, 0x00, 0x00, 0x00,
                        0x01, 0x00, 0x00, 0x00, 'a',  'b',  'c',  '\n'};
    CHECK_NOTHROW(usbtmc::decode_dev_dep_msg_in(good, 4, 64));
    for (const std::size_t i : {3, 9, 10, 11}) {
        CAPTURE(i);
        bytes b = good;
        b[i] = 0x20;
        try {
            usbtmc::decode_dev_dep_msg_in(b, 4, 64);
            FAIL("accepted");
        } catch (const usbtmc_error& e) {
            CHECK(e.reason() == k::reserved_bytes);
            CHECK(contains(e.what(), "header byte " + std::to_string(i) +
                                         " is 32: bytes 3 and 9-11 are reserved and must be 0"));
        }
        usbtmc::decode_rules lenient;
        lenient.check_reserved_bytes = false;
        CHECK(usbtmc::decode_dev_dep_msg_in(b, 4, 64, lenient).payload ==
              bytes(good.begin() + 12, good.end()));
    }
    // Through the device, and switched off by the quirk.
    test::scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.bulk_in_script.push_back([&t](std::size_t) {
        const std::uint8_t tag = t.sent.back()[1];
        return bytes{0x02, tag,  static_cast<std::uint8_t>(~tag),
                     0x00, 0x02, 0x00,
                     0x00, 0x00, 0x01,
                     0x00, 0x00, 0x7F,
                     '1',  '\n', 0x00,
                     0x00};
    });
    try {
        (void)dev.read();
        FAIL("accepted");
    } catch (const usbtmc_error& e) {
        CHECK(e.reason() == k::reserved_bytes);
    }
    usbtmc_quirks q;
    q.check_reserved_bytes = false;
    test::scripted_transport t2;
    usbtmc_device lenient(t2, q, fast());
    t2.bulk_in_script.push_back([&t2](std::size_t) {
        const std::uint8_t tag = t2.sent.back()[1];
        return bytes{0x02, tag,  static_cast<std::uint8_t>(~tag),
                     0x00, 0x02, 0x00,
                     0x00, 0x00, 0x01,
                     0x00, 0x00, 0x7F,
                     '1',  '\n', 0x00,
                     0x00};
    });
    CHECK(lenient.read() == "1");

    // The device side: byte 3 always, byte 9 except as a request's TermChar.
    bytes out = usbtmc::encode_dev_dep_msg_out(5, bytes{'*', 'R', 'S', 'T', '\n'}, true);
    out[3] = 1;
    CHECK_THROWS_AS(usbtmc::decode_bulk_out_header(out), usbtmc_error);
    out[3] = 0;
    out[9] = '\n';
    CHECK_THROWS_AS(usbtmc::decode_bulk_out_header(out), usbtmc_error);
    const auto req = usbtmc::encode_request_dev_dep_msg_in(6, 64, std::uint8_t{'\n'});
    CHECK(usbtmc::decode_bulk_out_header(req).term_char == '\n');
}
