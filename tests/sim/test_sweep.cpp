// The calibration sweep's description (dtof/calibrate/sweep.hpp): the steps
// in their documented order, a step applied to a capture's subframes, and the
// strict text form with its error messages.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "dtof/calibrate/sweep.hpp"
#include "dtof/core/constants.hpp"

using namespace dtof;

TEST_CASE("steps: frequency-major, phases over one turn, the zero offset first") {
    const auto spec = parse_sweep_spec("phases=8,frequency_offsets_hz=0,4,-4");
    CHECK(spec.phases == 8);
    CHECK(spec.frequency_offsets_hz == std::vector<double>{0.0, 4.0, -4.0});
    const auto steps = spec.steps();
    REQUIRE(steps.size() == 24);
    for (std::size_t i = 0; i < steps.size(); ++i) {
        CAPTURE(i);
        CHECK(steps[i].phase_offset_rad == two_pi * static_cast<double>(i % 8) / 8.0);
        CHECK(steps[i].frequency_offset_hz == (i < 8 ? 0.0 : i < 16 ? 4.0 : -4.0));
    }
    CHECK(steps[0].phase_offset_rad == 0.0);
    CHECK(steps[0].frequency_offset_hz == 0.0);
    // 0 listed later still comes first; the others keep their order
    const auto later = parse_sweep_spec("frequency_offsets_hz=4,-4,0 , phases=2").steps();
    REQUIRE(later.size() == 6);
    CHECK(later[0].frequency_offset_hz == 0.0);
    CHECK(later[2].frequency_offset_hz == 4.0);
    CHECK(later[4].frequency_offset_hz == -4.0);
    CHECK(later[3].phase_offset_rad == doctest::Approx(pi));
    // defaults, and units
    const auto d = parse_sweep_spec("phases=3");
    CHECK(d.frequency_offsets_hz == std::vector<double>{0.0});
    CHECK(d.steps().size() == 3);
    CHECK(parse_sweep_spec("frequency_offsets_hz=0,1.5kHz").frequency_offsets_hz[1] == 1500.0);
    CHECK(parse_sweep_spec("frequency_offsets_hz=-2e1").phases == 8);
    sweep_spec bad;
    bad.phases = 0;
    CHECK_THROWS_AS(bad.steps(), domain_error);
}

TEST_CASE("apply_sweep_step: every sensor subframe offset, phases wrapped, illumination kept") {
    capture_meta m;
    m.illumination_hz = 30e6;
    m.exposure_s = 1.5e-3;
    m.illumination_harmonics = {{1.0, 0.0}, {0.1, 0.2}};
    subframe a, b;
    a.sensor_frequency_hz = 30000666.666666668;
    a.phase_rad = 0.0;
    b.sensor_frequency_hz = 30e6;
    b.phase_rad = 1.5 * pi;
    b.start_s = 3e-3;
    b.plane = 1;
    m.subframes = {a, b};
    const auto s = apply_sweep_step(m, {0.75 * pi, -4.0});
    REQUIRE(s.subframes.size() == 2);
    CHECK(s.subframes[0].phase_rad == doctest::Approx(0.75 * pi));
    CHECK(s.subframes[1].phase_rad == doctest::Approx(0.25 * pi)); // 2.25 pi wrapped
    CHECK(s.subframes[0].sensor_frequency_hz == 30000666.666666668 - 4.0);
    CHECK(s.subframes[1].sensor_frequency_hz == 30e6 - 4.0);
    CHECK(s.subframes[1].start_s == 3e-3);
    CHECK(s.subframes[1].plane == 1);
    CHECK(s.illumination_hz == 30e6);
    CHECK(s.illumination_harmonics == m.illumination_harmonics);
    const auto zero = apply_sweep_step(m, {});
    CHECK(zero.subframes == m.subframes); // step 0 is the nominal capture
    for (double off : {-10.0, -1e-9, 2.0 * pi, 7.0 * pi}) {
        const double p = apply_sweep_step(m, {off, 0.0}).subframes[1].phase_rad;
        CHECK(p >= 0.0);
        CHECK(p < two_pi);
    }
    CHECK_THROWS_AS(apply_sweep_step(m, {0.0, -31e6}), domain_error);
    CHECK_THROWS_AS(apply_sweep_step(m, {std::nan(""), 0.0}), domain_error);
}

TEST_CASE("parse_sweep_spec: strict, with messages that quote the text and say what is expected") {
    const std::string expected = "expected phases=N,frequency_offsets_hz=F";
    struct bad_case {
        const char* text;
        const char* says;
    };
    const bad_case cases[] = {
        {"", "the sweep is empty"},
        {"phases=8,colours=3", "unknown key \"colours\""},
        {"phase=8", "unknown key \"phase\""},
        {"phases=0", "phases must be at least 1, got 0"},
        {"phases=-3", "phases must be at least 1"},
        {"phases=8,phases=4", "the key \"phases\" is given twice"},
        {"frequency_offsets_hz=0,frequency_offsets_hz=4", "given twice"},
        {"phases=eight", "phases \"eight\" is not a whole number"},
        {"phases=8.5", "is not a whole number"},
        {"phases=8,4", "phases takes one value"},
        {"frequency_offsets_hz=0,x", "the frequency offset \"x\""},
        {"frequency_offsets_hz=0,4,4", "the frequency offset \"4\" is listed twice"},
        {"frequency_offsets_hz=4,4.0Hz", "listed twice"},
        {"frequency_offsets_hz=inf", "the frequency offset \"inf\""},
        {"frequency_offsets_hz=nan", "the frequency offset \"nan\""},
        {"frequency_offsets_hz=1e400", "the frequency offset \"1e400\""},
        {"frequency_offsets_hz=4parsecs", "unknown unit"},
        {"phases=", "the key \"phases\" has no value"},
        {"8,frequency_offsets_hz=0", "\"8\" has no key"},
        {"phases=8,,frequency_offsets_hz=0", "an empty item"},
        {"phases=8,", "an empty item"},
    };
    for (const auto& c : cases) {
        CAPTURE(c.text);
        std::string message;
        try {
            (void)parse_sweep_spec(c.text);
        } catch (const domain_error& e) {
            message = e.what();
        }
        CAPTURE(message);
        CHECK(message.find("sweep \"" + std::string(c.text) + "\"") == 0);
        CHECK(message.find(c.says) != std::string::npos);
        CHECK(message.find(expected) != std::string::npos);
    }
}
