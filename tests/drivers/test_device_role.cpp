// What a USB device is to dtof (device_role.hpp), from its ids and strings.
#include <doctest/doctest.h>

#include <dtof/drivers/device_role.hpp>

#include <string>

using namespace dtof::drivers;

namespace {
usb_device_info device(std::uint16_t vid, std::uint16_t pid, std::string product,
                       std::string serial, bool usbtmc) {
    usb_device_info d;
    d.bus = 1;
    d.address = 4;
    d.port_path = "1-2.3";
    d.vendor_id = vid;
    d.product_id = pid;
    d.product = std::move(product);
    d.serial_number = std::move(serial);
    if (usbtmc) {
        usb_interface_info i;
        i.interface_class = usbtmc_interface_class;
        i.interface_subclass = usbtmc_interface_subclass;
        d.interfaces.push_back(i);
    }
    return d;
}
} // namespace

// Ids and strings as the devices report them: the DG1000Z is 1AB1:0642
// (pyvisa resource strings such as USB0::0x1AB1::0x0642::DG1ZA...::INSTR);
// a DS1000Z scope is 1AB1:04CE with product "DS1000Z Series" (its Linux
// dmesg in Teuniz/DSRemote issue #12); the rest are hand-written.
TEST_CASE("dtof devices: only signal generators are generators") {
    using r = device_role;
    CHECK(classify_device(device(0x1AB1, 0x0642, "DG1000Z Series", "DG1ZA201301244", true)) ==
          r::generator);
    CHECK(classify_device(device(0x1AB1, 0x04CE, "DS1000Z Series", "DS1ZA153401099", true)) ==
          r::instrument);
    // Found by its product string alone (another product id, same model family).
    CHECK(classify_device(device(0x1AB1, 0x9999, "DG1022Z", "", true)) == r::generator);
    CHECK(classify_device(device(0x1AB1, 0x9999, "DG4162", "", true)) == r::instrument);
    CHECK(classify_device(device(0x0957, 0x2807, "33522B", "MY57800256", true)) == r::generator);
    CHECK(classify_device(device(0x0957, 0x1A07, "34461A", "MY53200000", true)) == r::instrument);
    CHECK(classify_device(device(0xF4EC, 0x1102, "SDG1062X", "SDG1XDDC801438", true)) ==
          r::generator);
    CHECK(classify_device(device(0xF4EC, 0xEE38, "SDS1104X-E", "SDSMMEBQ4R0000", true)) ==
          r::instrument);
    CHECK(classify_device(device(0x1234, 0x5678, "Some Meter", "X", true)) == r::instrument);
    CHECK(classify_device(device(0x1C28, 0xC012, "CamBoard", "0005", false)) == r::camera);
    CHECK(classify_device(device(0x046D, 0xC52B, "Receiver", "", false)) == r::other);
}

TEST_CASE("a device is selected by serial number, bus path or bus.address") {
    const auto d = device(0x1AB1, 0x0642, "DG1000Z Series", "DG1ZA201301244", true);
    CHECK(device_selected(d, "DG1ZA201301244"));
    CHECK(device_selected(d, "1-2.3"));
    CHECK(device_selected(d, "1.4"));
    CHECK_FALSE(device_selected(d, "DG1ZA2013012"));
    CHECK_FALSE(device_selected(d, ""));
}
