// The dialect registry: one list the identification, the limits, the USB
// classification and the tool's names all come from.
#include <doctest/doctest.h>

#include <dtof/drivers/dialect_registry.hpp>
#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/signal_generator.hpp>
#include <dtof/drivers/usbtmc_device.hpp>

#include <set>
#include <string>

using namespace dtof::drivers;

TEST_CASE("dialect registry: names, lookup and the messages built from it") {
    const auto& all = dialect_registry();
    REQUIRE(all.size() == 3);
    std::set<std::string_view> names;
    for (const auto& e : all) {
        CAPTURE(e.family.name());
        CHECK(names.insert(e.family.name()).second); // names are unique
        CHECK(static_cast<bool>(e.make));
        CHECK(static_cast<bool>(e.model_matches));
        CHECK_FALSE(e.models.empty());
        CHECK(e.make()->family() == e.family);
        CHECK(find_dialect(e.family.name()) == &e);
        // Every model of the table is recognised by the dialect's own matcher.
        for (const auto& m : e.models)
            CHECK(e.model_matches(m.model));
    }
    CHECK(find_dialect("tektronix") == nullptr);
    CHECK_THROWS_AS(make_dialect(generator_family("tektronix")), driver_error);
    CHECK(dialect_names() == "keysight, rigol or siglent");
    CHECK(dialect_names("|", "|") == "keysight|rigol|siglent");
    CHECK(supported_generators() ==
          "Keysight/Agilent 33500B and 33600A, Rigol DG1000Z, and Siglent SDG X series");
    CHECK(generator_family::rigol_dg1000z.name() == "rigol");
}

TEST_CASE("dialect registry: *IDN? and USB identification in one place") {
    instrument_identity id;
    id.manufacturer = "Agilent Technologies";
    id.model = "33522A";
    REQUIRE(match_identity(id) != nullptr);
    CHECK(match_identity(id)->family == generator_family::keysight_trueform);
    id.manufacturer = "RIGOL TECHNOLOGIES";
    id.model = "DG1032Z";
    CHECK(match_identity(id)->family == generator_family::rigol_dg1000z);
    id.model = "DG4162"; // a Rigol generator of another dialect
    CHECK(match_identity(id) == nullptr);
    id.manufacturer = "Keysight Technologies";
    id.model = "DG1032Z"; // the model of another maker
    CHECK(match_identity(id) == nullptr);

    CHECK(match_usb_device(0x1AB1, 0x0642, "", "")->family == generator_family::rigol_dg1000z);
    CHECK(match_usb_device(0x0957, 0x2807, "33522B", "")->family ==
          generator_family::keysight_trueform);
    CHECK(match_usb_device(0xF4EC, 0x1102, "", "SDG1XDDC801438")->family ==
          generator_family::siglent_sdg);
    CHECK(match_usb_device(0x1AB1, 0x04CE, "DS1000Z Series", "DS1ZA153401099") == nullptr);
    CHECK(generator_vendor(0xF4ED));
    CHECK_FALSE(generator_vendor(0x1C28));
}

TEST_CASE("dialect registry: limits come from the dialect's model table") {
    instrument_identity id;
    id.model = "dg1062z";
    const auto l = limits_for(id, generator_family::rigol_dg1000z);
    CHECK(l.model == "DG1062Z");
    CHECK(l.max_sine_hz == 60e6);
    id.model = "DG1099Z";
    const auto u = limits_for(id, generator_family::rigol_dg1000z);
    CHECK(u.max_sine_hz == 25e6); // the family's lowest
    CHECK(u.phase_resolution_deg == 0.1);
    CHECK(u.model.find("unknown model") != std::string::npos);
}

TEST_CASE("the emulator refuses a dialect it does not emulate") {
    CHECK_THROWS_AS(emulated_generator(generator_family("tektronix")), driver_error);
}
