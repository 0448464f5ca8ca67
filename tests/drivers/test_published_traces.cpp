// The USBTMC read path replayed against byte sequences that real
// instruments were reported sending, each test naming its source. Where a
// report shows only the count of some bytes and not their values, the test
// says so and fills them by hand.
#include <doctest/doctest.h>

#include <string>

#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/usbtmc_device.hpp>

#include "scripted_transport.hpp"

using namespace dtof::drivers;
using dtof::drivers::test::scripted_transport;
using bytes = std::vector<std::uint8_t>;

namespace {

usbtmc_options fast() {
    usbtmc_options o;
    o.timeout = milliseconds(5);
    o.trailer_timeout = milliseconds(1);
    o.drain_timeout = milliseconds(1);
    o.status_poll_interval = milliseconds(0);
    o.max_status_polls = 5;
    return o;
}

bytes text(std::string_view s) {
    return bytes(s.begin(), s.end());
}

bytes cat(bytes a, const bytes& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

/// A DEV_DEP_MSG_IN header written out byte by byte (USBTMC 1.0 Table 8).
bytes header(std::uint8_t tag, std::uint32_t size, bool eom) {
    return {0x02,
            tag,
            static_cast<std::uint8_t>(~tag),
            0x00,
            static_cast<std::uint8_t>(size),
            static_cast<std::uint8_t>(size >> 8),
            static_cast<std::uint8_t>(size >> 16),
            static_cast<std::uint8_t>(size >> 24),
            static_cast<std::uint8_t>(eom ? 0x01 : 0x00),
            0x00,
            0x00,
            0x00};
}

} // namespace

// dpenkler/linux-usbtmc issue #8 ("Rigol DS1054Z data issue caused by small
// packet sizes supported by this device"), the dmesg of `echo "*idn?"` on a
// DS1074Z: the host sends the 20-byte DEV_DEP_MSG_OUT below; the first bulk
// read returns 64 bytes (header with N_characters 55, bTransAttr 1, then 52
// bytes), the second returns actual(4). The log prints the 64 bytes (the
// serial number shows as zero bytes) but not the last 4: they are the 3
// remaining message bytes and one alignment byte, filled here as "P3\n", 0.
TEST_CASE("trace: Rigol DS1074Z *idn? arrives as 64 + 4 bytes (linux-usbtmc #8)") {
    const bytes first = {0x02, 0x02, 0xfd, 0x00, 0x37, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00,
                         0x00, 0x52, 0x49, 0x47, 0x4f, 0x4c, 0x20, 0x54, 0x45, 0x43, 0x48,
                         0x4e, 0x4f, 0x4c, 0x4f, 0x47, 0x49, 0x45, 0x53, 0x2c, 0x44, 0x53,
                         0x31, 0x30, 0x37, 0x34, 0x5a, 0x2c, 0x44, 0x53, 0x31, 0x5a, 0x00,
                         0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x2c, 0x30,
                         0x30, 0x2e, 0x30, 0x34, 0x2e, 0x30, 0x34, 0x2e, 0x53};
    REQUIRE(first.size() == 64);
    for (const auto& quirks : {usbtmc_quirks{}, find_usbtmc_quirks(0x1AB1, 0x04CE)}) {
        CAPTURE(quirks.name);
        scripted_transport t;
        usbtmc_device dev(t, quirks, fast());
        t.raw(first);
        t.raw({'P', '3', '\n', 0x00});
        const std::string got = dev.query("*idn?");
        CHECK(t.sent[0] == bytes{0x01, 0x01, 0xfe, 0x00, 0x06, 0x00, 0x00, 0x00, 0x01, 0x00,
                                 0x00, 0x00, 0x2a, 0x69, 0x64, 0x6e, 0x3f, 0x0a, 0x00, 0x00});
        REQUIRE(got.size() == 54); // 55 without the newline
        CHECK(got.substr(0, 27) == "RIGOL TECHNOLOGIES,DS1074Z,");
        CHECK(got.substr(41) == ",00.04.04.SP3");
        CHECK(t.sent.size() == 2); // one request: the rest had no header of its own
        CHECK(t.controls.empty()); // nothing was aborted
    }
}

// The DG1000Z case as reported for a DG1062Z (USB 1AB1:0642, 64-byte bulk
// packets): a 53-byte *IDN? payload in two bulk reads, header + 52 bytes and
// then the rest. The report gives the split, not the bytes: the identity
// string here is written to that length by hand.
TEST_CASE("trace: a DG1000Z response split as header + 52 bytes, then the rest") {
    const std::string idn = "Rigol Technologies,DG1062Z,DG1Z000000001,00.01.14.SP\n";
    REQUIRE(idn.size() == 53);
    scripted_transport t;
    usbtmc_device dev(t, find_usbtmc_quirks(0x1AB1, 0x0642), fast());
    CHECK(dev.quirks().name == "standard USBTMC 1.0");
    t.raw(cat(header(2, 53, true), text(idn.substr(0, 52))));
    t.raw({'\n', 0x00, 0x00, 0x00}); // the last byte and 3 alignment bytes
    CHECK(dev.query("*IDN?") == idn.substr(0, 52));
    CHECK(t.sent.size() == 2);
}

// pyvisa/pyvisa-py pull request #449, comment of 2024-09-21: an SDG1062X
// answers *IDN? with these three bulk reads (Python byte literals there):
//   b'\x02\x02\xfd\x004\x00\x00\x00\x00\x00\x00\x00Siglent
//   Technologies,SDG1062X,SDG1XDDC801438,1.01.01' b'.33R'
//   b'\x02\x03\xfc\x00\x06\x00\x00\x00\x01\x00\x00\x008\n\x00\x00\x00\x00\x00\x00'
// TransferSize 52 and no EOM in a full 64-byte packet, 4 more message bytes
// in a short packet, then a second transfer whose TransferSize 6 covers the
// last 2 bytes and 4 zeros. The two TransferSize fields add up to the 58
// bytes of the message.
TEST_CASE("trace: Siglent SDG1062X *IDN? with a TransferSize that undercounts (pyvisa-py #449)") {
    const bytes a =
        cat(bytes{0x02, 0x02, 0xfd, 0x00, '4', 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},
            text("Siglent Technologies,SDG1062X,SDG1XDDC801438,1.01.01"));
    const bytes b = text(".33R");
    const bytes c = {0x02, 0x03, 0xfc, 0x00, 0x06, 0x00, 0x00, 0x00, 0x01, 0x00,
                     0x00, 0x00, '8',  '\n', 0x00, 0x00, 0x00, 0x00, 0x00, 0x00};
    REQUIRE(a.size() == 64);
    SUBCASE("with the Siglent quirk the message is whole") {
        scripted_transport t;
        const auto q = find_usbtmc_quirks(0xF4EC, 0x1102);
        REQUIRE(q.transfer_size_undercounts);
        usbtmc_device dev(t, q, fast());
        t.raw(a);
        t.raw(b);
        t.raw(c);
        CHECK(dev.query("*IDN?") == "Siglent Technologies,SDG1062X,SDG1XDDC801438,1.01.01.33R8");
        REQUIRE(t.sent.size() == 3);
        CHECK(t.sent[1][1] == 2);
        CHECK(t.sent[2][1] == 3);
        CHECK(t.controls.empty());
    }
    SUBCASE("read by the standard rules the 4 bytes are alignment, as pyvisa-py and Linux read "
            "them") {
        scripted_transport t;
        usbtmc_device dev(t, {}, fast());
        dev.set_last_btag(1); // the trace's requests carry bTags 2 and 3
        t.raw(a);
        t.raw(b);
        t.raw(c);
        const std::string got = dev.read_raw();
        CHECK(got == std::string("Siglent Technologies,SDG1062X,SDG1XDDC801438,1.01.018\n") +
                         std::string(4, '\0'));
    }
}

// Linux drivers/usb/class/usbtmc.c, usbtmc_generic_read with
// USBTMC_FLAG_IGNORE_TRAILER: "The device may send extra alignment bytes (up
// to wMaxPacketSize - 1) to avoid sending a zero-length packet".
TEST_CASE("padding instead of a zero-length packet: up to wMaxPacketSize - 1 bytes") {
    const std::string msg(52, 'x'); // header + 52 = 64: a full packet
    SUBCASE("in the same transfer") {
        scripted_transport t;
        usbtmc_device dev(t, {}, fast());
        t.raw(cat(cat(header(1, 52, true), text(msg)), bytes(12, 0)));
        CHECK(dev.read_raw() == msg);
    }
    SUBCASE("as a short packet after the full one") {
        scripted_transport t;
        usbtmc_device dev(t, {}, fast());
        t.raw(cat(header(1, 52, true), text(msg)));
        t.raw(bytes(4, 0));
        CHECK(dev.read_raw() == msg);
        CHECK(t.bulk_in_script.empty());
    }
    SUBCASE("63 bytes are accepted, 64 are not") {
        scripted_transport t;
        usbtmc_device dev(t, {}, fast());
        t.raw(cat(cat(header(1, 52, true), text(msg)), bytes(63, 0)));
        CHECK(dev.read_raw() == msg);
        t.raw(cat(cat(header(2, 52, true), text(msg)), bytes(64, 0)));
        try {
            dev.read_raw();
            FAIL("accepted");
        } catch (const usbtmc_error& e) {
            CHECK(e.reason() == usbtmc_error::kind::overlong_payload);
        }
    }
    SUBCASE("a 512-byte endpoint allows 511") {
        scripted_transport t;
        t.packet = 512;
        usbtmc_device dev(t, {}, fast());
        t.raw(cat(cat(header(1, 52, true), text(msg)), bytes(511 - 64 + 12, 0)));
        CHECK(dev.read_raw() == msg);
    }
}

// pyvisa/pyvisa-py issue #463: a Rigol DS1102Z-E whose *IDN? response is
// exactly wMaxPacketSize (64) bytes sends no zero-length packet after it.
// The read must end after the short trailer wait, without an abort.
TEST_CASE("a full last packet without a zero-length packet ends the read after a short wait") {
    const std::string msg(52, 'r');
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.raw(cat(header(1, 52, true), text(msg)));
    CHECK(dev.read_raw() == msg);
    CHECK(t.controls.empty());
}

TEST_CASE("a zero-length packet before TransferSize is a short payload") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.raw(cat(header(1, 60, true), text(std::string(52, 'y'))));
    t.raw({});
    try {
        dev.read_raw();
        FAIL("accepted");
    } catch (const usbtmc_error& e) {
        CHECK(e.reason() == usbtmc_error::kind::short_payload);
    }
}

// USBTMC 1.0, 4.2.1.2-4.2.1.3, as Linux usbtmc.c usbtmc_ioctl_abort_bulk_out_tag
// does it: INITIATE_ABORT_BULK_OUT (bmRequestType 0xA2, bRequest 1, wValue =
// bTag, wIndex = Bulk-OUT endpoint, wLength 2), CHECK_ABORT_BULK_OUT_STATUS
// (bRequest 2, wLength 8) while PENDING, then CLEAR_FEATURE(ENDPOINT_HALT).
TEST_CASE("a timed-out bulk OUT is aborted: INITIATE, CHECK until success, clear halt") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.bulk_out_timeout_at = 1;
    t.control_script.push_back({usbtmc::status_success, 0x01});
    t.control_script.push_back({usbtmc::status_pending, 0, 0, 0, 0, 0, 0, 0});
    t.control_script.push_back({usbtmc::status_success, 0, 0x10, 0, 0, 0, 0, 0});
    CHECK_THROWS_AS(dev.write("*RST"), timeout_error);
    REQUIRE(t.controls.size() == 3);
    CHECK(t.controls[0].setup.request_type == 0xA2);
    CHECK(t.controls[0].setup.request == 1);
    CHECK(t.controls[0].setup.value == 1);
    CHECK(t.controls[0].setup.index == 0x02);
    CHECK(t.controls[0].length == 2);
    CHECK(t.controls[1].setup.request == 2);
    CHECK(t.controls[1].setup.index == 0x02);
    CHECK(t.controls[1].length == 8);
    CHECK(t.controls[2].setup.request == 2);
    CHECK(t.halts_out == 1);
}

TEST_CASE("a failed REQUEST_DEV_DEP_MSG_IN is aborted as a bulk OUT too") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.bulk_out_timeout_at = 2; // the write goes out, the read request does not
    t.control_script.push_back({usbtmc::status_transfer_not_in_progress, 0x02});
    CHECK_THROWS_AS(dev.query("*IDN?"), timeout_error);
    REQUIRE(t.controls.size() == 1);
    CHECK(t.controls[0].setup.request == 1);
    CHECK(t.controls[0].setup.value == 2);
    CHECK(t.halts_out == 1);
}

// Linux usbtmc.c, usbtmc_ioctl_abort_bulk_in_tag: STATUS_TRANSFER_NOT_IN_PROGRESS
// means "a transfer in progress, but the specified bTag does not match" or
// "no transfer in progress, but the Bulk-OUT FIFO is not empty". Stale bytes
// are drained and the device cleared, so they are not read as the next answer.
TEST_CASE("INITIATE_ABORT_BULK_IN answered TRANSFER_NOT_IN_PROGRESS drains and clears") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.control_script.push_back({usbtmc::status_transfer_not_in_progress, 0x00});
    t.raw(cat(header(7, 2, true), text("1\n")));                // a stale answer left in the FIFO
    t.control_script.push_back({usbtmc::status_success});       // INITIATE_CLEAR
    t.control_script.push_back({usbtmc::status_success, 0x00}); // CHECK_CLEAR_STATUS
    dev.abort_bulk_in(9);
    REQUIRE(t.controls.size() == 3);
    CHECK(t.controls[0].setup.request == 3);
    CHECK(t.controls[0].setup.value == 9);
    CHECK(t.controls[1].setup.request == 5);
    CHECK(t.controls[2].setup.request == 6);
    CHECK(t.bulk_in_script.empty());
    CHECK(t.halts_out == 1);
}
