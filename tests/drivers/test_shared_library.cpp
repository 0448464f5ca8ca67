// Links against the shared build of dtof::drivers (libdtof_drivers_shared.so)
// and runs a round trip through it: proof that the library builds and works
// as a shared object, not only as the default static archive.
#include <doctest/doctest.h>

#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/signal_generator.hpp>
#include <dtof/drivers/usbtmc_device.hpp>
#include <dtof/drivers/usbtmc_header.hpp>

#include <string>
#include <vector>

using namespace dtof::drivers;

TEST_CASE("the shared library frames USBTMC and drives the emulated instrument") {
    const std::string idn = "*IDN?\n";
    const auto f =
        usbtmc::encode_dev_dep_msg_out(1, std::vector<std::uint8_t>(idn.begin(), idn.end()), true);
    CHECK(f == std::vector<std::uint8_t>{0x01, 0x01, 0xFE, 0x00, 0x06, 0x00, 0x00,
                                         0x00, 0x01, 0x00, 0x00, 0x00, 0x2A, 0x49,
                                         0x44, 0x4E, 0x3F, 0x0A, 0x00, 0x00});
    emulated_generator emu(generator_family::siglent_sdg);
    usbtmc_device tmc(emu);
    signal_generator gen(tmc);
    CHECK(gen.dialect().family() == generator_family::siglent_sdg);
    const channel_program p[] = {{1, {30e6, 1.0, 0.0, 0.0}}};
    gen.program(p, 1.5e-3);
    CHECK(emu.channel(1).frequency_hz == 30e6);
}
