#include <cstdio>
#include <dtof/drivers/device_role.hpp>
#include <dtof/drivers/emulated_generator.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/signal_generator.hpp>
#include <dtof/drivers/simulated_camera.hpp>
#include <dtof/drivers/usb_context.hpp>
#include <dtof/drivers/usbtmc_device.hpp>

int main() {
    using namespace dtof::drivers;
    // The USB bus, if there is one here (no devices is no error).
    int generators = 0;
    try {
        usb_context ctx;
        for (const auto& d : ctx.enumerate({}, true))
            generators += classify_device(d) == device_role::generator;
    } catch (const driver_error& e) {
        std::printf("no USB: %s\n", e.what());
    }
    // The emulated generator through the library, and the simulated camera.
    emulated_generator emu(generator_family::keysight_trueform);
    usbtmc_device tmc(emu);
    signal_generator gen(tmc);
    simulated_camera cam(
        [](std::span<const dtof::subframe>, double, int) {
            return rendered_plane{dtof::image_buffer<float>(2, 2, 1.0f), {}};
        },
        2, 2);
    const int rc = gen.describe().empty() || cam.width() != 2 ? 1 : 0;
    std::printf("dtof drivers consumer (%d generator(s) on USB; %s; drivers: exit %d)\n",
                generators, gen.describe().c_str(), rc);
    return rc;
}
