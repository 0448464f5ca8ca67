// dtof/core/quantity.hpp against hand-computed values, and the junk it refuses.
#include <doctest/doctest.h>

#include <dtof/core/quantity.hpp>

#include <string>

using dtof::frequency_unit;
using dtof::parse_quantity;
using dtof::time_unit;

TEST_CASE("quantity: numbers, SI prefixes and the bare unit") {
    CHECK(parse_quantity("30MHz", frequency_unit) == 30e6);
    CHECK(parse_quantity("30mhz", frequency_unit) == 30e6); // case does not matter
    CHECK(parse_quantity("30000kHz", frequency_unit) == 30e6);
    CHECK(parse_quantity("1.5GHz", frequency_unit) == 1.5e9);
    CHECK(parse_quantity("+4Hz", frequency_unit) == 4.0);
    CHECK(parse_quantity("-4Hz", frequency_unit) == -4.0);
    CHECK(parse_quantity("30e6", frequency_unit) == 30e6);
    CHECK(parse_quantity(" 30 MHz ", frequency_unit) == 30e6);
    CHECK(parse_quantity(".5Hz", frequency_unit) == 0.5);
    CHECK(parse_quantity("1.5ms", time_unit) == doctest::Approx(1.5e-3).epsilon(1e-15));
    CHECK(parse_quantity("1500us", time_unit) == doctest::Approx(1.5e-3).epsilon(1e-15));
    CHECK(parse_quantity("15ns", time_unit) == doctest::Approx(15e-9).epsilon(1e-15));
    CHECK(parse_quantity("2s", time_unit) == 2.0);
    CHECK(parse_quantity("2.5e-3s", time_unit) == 2.5e-3);
    CHECK(parse_quantity("-1ms", time_unit) == -1e-3);
    CHECK(parse_quantity("150m/s", dtof::speed_unit) == 150.0);
    CHECK(parse_quantity("150", dtof::speed_unit) == 150.0);
    CHECK(parse_quantity("1.5km/s", dtof::speed_unit) == 1500.0);
    CHECK(parse_quantity("250mm/s", dtof::speed_unit) == 0.25);
    CHECK_THROWS_AS(parse_quantity("150m", dtof::speed_unit), dtof::domain_error);
    CHECK_THROWS_AS(parse_quantity("150m/ss", dtof::speed_unit), dtof::domain_error);
    CHECK(parse_quantity("1.2m", dtof::length_unit) == 1.2);
    CHECK(parse_quantity("1.2", dtof::length_unit) == 1.2);
    CHECK(parse_quantity("120cm", dtof::length_unit) == doctest::Approx(1.2).epsilon(1e-15));
    CHECK(parse_quantity("1200 mm", dtof::length_unit) == doctest::Approx(1.2).epsilon(1e-15));
    CHECK_THROWS_AS(parse_quantity("1.2km", dtof::length_unit), dtof::domain_error);
    CHECK_THROWS_AS(parse_quantity("1.2m/s", dtof::length_unit), dtof::domain_error);
}

TEST_CASE("quantity: junk is refused with the text, the quantity and the units") {
    for (const char* junk :
         {"30MHzz", "30 M Hz", "30XHz", "1e400Hz", "1e400", "0x10Hz", "inf", "nan", "-inf", "",
          "  ", "MHz", "e5", ".", "+-1Hz", "30Hz2", "1ms", "1,5MHz"}) {
        CAPTURE(junk);
        CHECK_THROWS_AS(parse_quantity(junk, frequency_unit, "the frequency"), dtof::domain_error);
    }
    CHECK_THROWS_AS(parse_quantity("1.5Hz", time_unit), dtof::domain_error);
    // overflows only once scaled
    CHECK_THROWS_AS(parse_quantity("1e308GHz", frequency_unit), dtof::domain_error);
    try {
        parse_quantity("30MHzz", frequency_unit, "the illumination frequency");
        FAIL("no error");
    } catch (const dtof::domain_error& e) {
        const std::string m = e.what();
        CHECK(m.find("the illumination frequency \"30MHzz\"") != std::string::npos);
        CHECK(m.find("Hz, kHz, MHz or GHz") != std::string::npos);
    }
    try {
        parse_quantity("1e400Hz", frequency_unit, "the frequency");
        FAIL("no error");
    } catch (const dtof::domain_error& e) {
        CHECK(std::string(e.what()).find("beyond the range of a double") != std::string::npos);
    }
}

TEST_CASE("quantity: split into number and unit as written") {
    const auto q = dtof::split_quantity("1.5 ms");
    CHECK(q.value == 1.5);
    CHECK(q.unit == "ms");
    CHECK(dtof::split_quantity("7").unit.empty());
    CHECK(dtof::unit_spellings(time_unit) == "s, ms, us or ns");
}
