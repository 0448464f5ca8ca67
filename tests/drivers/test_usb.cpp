// The libusb layer on this machine, which may have no USB bus at all: libusb
// initialises (or fails with a message saying what to check), enumeration
// returns only what matches, and libusb error codes become messages that
// say what to do.
#include <doctest/doctest.h>

#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/usb_context.hpp>
#include <dtof/drivers/usb_error_text.hpp>

#include <filesystem>
#include <string>

using namespace dtof::drivers;

namespace {
bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}
} // namespace

TEST_CASE("libusb initialises and enumerates without throwing") {
    try {
        usb_context ctx;
        usb_match m;
        m.vendor_id = 0x0957;
        const auto keysight = ctx.enumerate(m);
        for (const auto& d : keysight)
            CHECK(d.vendor_id == 0x0957);
        usb_match tmc;
        tmc.interface_class = usbtmc_interface_class;
        tmc.interface_subclass = usbtmc_interface_subclass;
        for (const auto& d : ctx.enumerate(tmc))
            CHECK(d.find_interface(usbtmc_interface_class, usbtmc_interface_subclass) != nullptr);
        if (!std::filesystem::exists("/dev/bus/usb")) {
            // No usbfs: nothing can be listed.
            CHECK(ctx.enumerate().empty());
        }
        ctx.handle_events(std::chrono::milliseconds(1));
    } catch (const usb_error& e) {
        // Acceptable only with a message that says what to check.
        MESSAGE("libusb_init failed: " << e.what());
        CHECK(contains(e.what(), "initialise libusb"));
    }
}

TEST_CASE("a device descriptor matches by ids and interface class") {
    usb_device_info d;
    d.vendor_id = 0x1AB1;
    d.product_id = 0x0642;
    d.bus = 1;
    d.address = 7;
    d.interfaces.push_back({0, 0, 0xFE, 0x03, 0x01, {{0x81, 0x02, 64}, {0x02, 0x02, 64}}});
    CHECK(d.id() == "1ab1:0642 (bus 1, address 7)");
    usb_match m;
    CHECK(m.matches(d));
    m.vendor_id = 0x1AB1;
    m.interface_class = 0xFE;
    m.interface_subclass = 0x03;
    CHECK(m.matches(d));
    m.product_id = 0x0643;
    CHECK_FALSE(m.matches(d));
    usb_match other;
    other.interface_class = 0x0E; // video
    CHECK_FALSE(other.matches(d));
    CHECK(d.find_interface(0xFE, 0x03)->endpoints[0].is_in());
    CHECK(d.find_interface(0xFE, 0x03)->endpoints[0].is_bulk());
    CHECK_FALSE(d.find_interface(0xFE, 0x03)->endpoints[1].is_in());
}

TEST_CASE("libusb errors become messages that say what to do") {
    usb_operation op;
    op.what = "open";
    op.device = "0957:2807 (bus 1, address 4)";
    op.vendor_id = 0x0957;
    op.product_id = 0x2807;
    // LIBUSB_ERROR_ACCESS = -3: the udev rule, with this vendor id.
    const std::string access = explain_libusb_error(-3, op);
    CHECK(contains(access, "SUBSYSTEM==\"usb\", ATTR{idVendor}==\"0957\""));
    CHECK(contains(access, "MODE=\"0666\""));
    CHECK(contains(access, "/etc/udev/rules.d/"));
    // LIBUSB_ERROR_BUSY = -6, held by usbtmc.
    op.what = "claim";
    op.interface_number = 0;
    op.holder = "usbtmc";
    const std::string busy = explain_libusb_error(-6, op);
    CHECK(contains(busy, "interface 0"));
    CHECK(contains(busy, "'usbtmc'"));
    CHECK(contains(busy, "rmmod usbtmc"));
    // LIBUSB_ERROR_TIMEOUT = -7, with the bound.
    op.timeout = std::chrono::milliseconds(250);
    CHECK(contains(explain_libusb_error(-7, op), "250 ms"));
    // LIBUSB_ERROR_NO_DEVICE = -4, LIBUSB_ERROR_PIPE = -9.
    CHECK(contains(explain_libusb_error(-4, op), "unplugged"));
    op.endpoint = 0x81;
    CHECK(contains(explain_libusb_error(-9, op), "clear_halt"));
    CHECK(contains(explain_libusb_error(-9, op), "endpoint 0x81"));
}

TEST_CASE("libusb codes map to exception classes") {
    usb_operation op;
    op.what = "test";
    CHECK_THROWS_AS(throw_libusb_error(-3, op), usb_access_denied);
    CHECK_THROWS_AS(throw_libusb_error(-6, op), usb_busy);
    CHECK_THROWS_AS(throw_libusb_error(-9, op), endpoint_stalled);
    CHECK_THROWS_AS(throw_libusb_error(-7, op), timeout_error);
    CHECK_THROWS_AS(throw_libusb_error(-4, op), device_lost);
    try {
        throw_libusb_error(-1, op);
    } catch (const usb_error& e) {
        CHECK(e.code() == -1);
    }
}
