// The USBTMC session over a scripted transport: exact transfers sent, the
// read loop until EOM, the vendor quirks, device clear and abort with their
// bounded status loops.
#include <doctest/doctest.h>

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
    o.status_poll_interval = milliseconds(0);
    o.max_status_polls = 5;
    return o;
}
} // namespace

TEST_CASE("write adds the newline and frames one message") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    dev.write("*IDN?");
    REQUIRE(t.sent.size() == 1);
    CHECK(t.sent[0] == bytes{0x01, 0x01, 0xFE, 0x00, 0x06, 0x00, 0x00, 0x00, 0x01, 0x00,
                             0x00, 0x00, '*',  'I',  'D',  'N',  '?',  '\n', 0x00, 0x00});
}

TEST_CASE("a long message is split with EOM on the last transfer only") {
    scripted_transport t;
    auto o = fast();
    o.write_chunk = 4;
    usbtmc_device dev(t, {}, o);
    dev.write_raw("ABCDEFGHIJ");
    REQUIRE(t.sent.size() == 3);
    CHECK(t.sent[0][8] == 0x00);
    CHECK(t.sent[1][8] == 0x00);
    CHECK(t.sent[2][8] == 0x01);
    CHECK(t.sent[0][4] == 4);
    CHECK(t.sent[2][4] == 2);
    CHECK(t.sent[0][1] == 1);
    CHECK(t.sent[1][1] == 2);
    CHECK(t.sent[2][1] == 3);
}

TEST_CASE("a query requests the response and strips the terminator") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.answer("Keysight Technologies,33622A,MY1,A.01\n");
    CHECK(dev.query("*IDN?") == "Keysight Technologies,33622A,MY1,A.01");
    REQUIRE(t.sent.size() == 2);
    // The request: MsgID 2, bTag 2 (the write used 1), TransferSize = read_chunk = 65536.
    CHECK(t.sent[1] ==
          bytes{0x02, 0x02, 0xFD, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00});
}

TEST_CASE("the read continues with a fresh request until EOM") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.answer("AB", false);
    t.answer("C\n", true);
    CHECK(dev.read() == "ABC");
    REQUIRE(t.sent.size() == 2);
    CHECK(t.sent[0][0] == 2);
    CHECK(t.sent[1][0] == 2);
    CHECK(t.sent[1][1] == t.sent[0][1] + 1);
}

TEST_CASE("an empty response without EOM is an error, not a loop") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.answer("", false);
    try {
        dev.read();
        FAIL("accepted");
    } catch (const usbtmc_error& e) {
        CHECK(e.reason() == usbtmc_error::kind::missing_eom);
    }
}

TEST_CASE("Rigol quirk: one request, header-less continuation transfers") {
    scripted_transport t;
    auto q = find_usbtmc_quirks(0x1AB1, 0x04CE);
    REQUIRE(q.single_request_per_message);
    usbtmc_device dev(t, q, fast());
    // Header announces 6 bytes, first transfer carries 2, the rest comes bare.
    t.raw({0x02, 0x01, 0xFE, 0x00, 0x06, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 'h', 'e'});
    t.raw({'l', 'l', 'o', '\n'});
    CHECK(dev.read() == "hello");
    CHECK(t.sent.size() == 1);
}

TEST_CASE("quirk table: caller entries first, then built-in, else standard") {
    CHECK(find_usbtmc_quirks(0x1334, 0x1234).max_transfer_size == 63);
    CHECK(find_usbtmc_quirks(0x1334, 0x1234).ends_without_eom);
    CHECK_FALSE(find_usbtmc_quirks(0x0957, 0x2807).single_request_per_message);
    usbtmc_quirk_entry mine{0x0957, 0x2807, {}};
    mine.quirks.trailing_bytes_allowed = 63;
    const usbtmc_quirk_entry extra[] = {mine};
    CHECK(find_usbtmc_quirks(0x0957, 0x2807, extra).trailing_bytes_allowed == 63);
    CHECK(find_usbtmc_quirks(0x0957, 0x2808, extra).trailing_bytes_allowed == 3);
}

TEST_CASE("Advantest quirk: 63-byte chunks, each transfer a whole message") {
    scripted_transport t;
    usbtmc_device dev(t, find_usbtmc_quirks(0x1334, 1), fast());
    t.answer("+1.0E+00\n", false);
    CHECK(dev.read() == "+1.0E+00");
    CHECK(t.sent[0][4] == 63);
}

TEST_CASE("a timed-out read is aborted with INITIATE_ABORT_BULK_IN for its bTag") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.control_script.push_back({usbtmc::status_success, 0x01}); // INITIATE_ABORT_BULK_IN
    t.control_script.push_back({usbtmc::status_success, 0, 0, 0, 0, 0, 0, 0}); // CHECK
    CHECK_THROWS_AS(dev.read(), timeout_error);
    REQUIRE(t.controls.size() == 2);
    CHECK(t.controls[0].setup.request_type == 0xA2);
    CHECK(t.controls[0].setup.request == 3);
    CHECK(t.controls[0].setup.value == 1); // the read's bTag
    CHECK(t.controls[0].setup.index == 0x81);
    CHECK(t.controls[0].length == 2);
    CHECK(t.controls[1].setup.request == 4);
    CHECK(t.controls[1].length == 8);
}

TEST_CASE("device clear: INITIATE_CLEAR, CHECK_CLEAR_STATUS until success, clear halt") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.control_script.push_back({usbtmc::status_success});
    t.control_script.push_back({usbtmc::status_pending, 0x00});
    t.control_script.push_back({usbtmc::status_success, 0x00});
    dev.clear();
    REQUIRE(t.controls.size() == 3);
    CHECK(t.controls[0].setup.request_type == 0xA1);
    CHECK(t.controls[0].setup.request == 5);
    CHECK(t.controls[0].setup.index == 3); // the interface number
    CHECK(t.controls[0].length == 1);
    CHECK(t.controls[1].setup.request == 6);
    CHECK(t.controls[1].length == 2);
    CHECK(t.halts_out == 1);
}

TEST_CASE("a clear that stays pending ends after the bounded number of polls") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.control_script.push_back({usbtmc::status_success});
    for (int i = 0; i < 10; ++i)
        t.control_script.push_back({usbtmc::status_pending, 0x00});
    try {
        dev.clear();
        FAIL("no error");
    } catch (const usbtmc_error& e) {
        CHECK(e.reason() == usbtmc_error::kind::still_pending);
    }
    CHECK(t.controls.size() == 1 + 5);
}

TEST_CASE("a refused clear reports the status") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    t.control_script.push_back({usbtmc::status_failed});
    try {
        dev.clear();
        FAIL("no error");
    } catch (const usbtmc_error& e) {
        CHECK(e.reason() == usbtmc_error::kind::request_failed);
        CHECK(std::string(e.what()).find("STATUS_FAILED") != std::string::npos);
    }
}

TEST_CASE("GET_CAPABILITIES is parsed") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    bytes caps(24, 0);
    caps[0] = 1;
    caps[2] = 0x00;
    caps[3] = 0x01;
    caps[4] = 0x04; // indicator pulse
    caps[5] = 0x01; // TermChar
    caps[12] = 0x00;
    caps[13] = 0x01;
    caps[14] = 0x07;
    caps[15] = 0x0F;
    t.control_script.push_back(caps);
    const auto c = dev.get_capabilities();
    CHECK(t.controls[0].setup.request == 7);
    CHECK(t.controls[0].length == 24);
    CHECK(c.bcd_usbtmc == 0x0100);
    CHECK(c.indicator_pulse);
    CHECK_FALSE(c.talk_only);
    CHECK(c.term_char);
    CHECK(c.bcd_usb488 == 0x0100);
    CHECK(c.usb488_interface == 0x07);
    CHECK(c.usb488_device == 0x0F);
}

TEST_CASE("bTag wraps from 255 to 1 across messages") {
    scripted_transport t;
    usbtmc_device dev(t, {}, fast());
    dev.set_last_btag(254);
    dev.write("A");
    dev.write("B");
    dev.write("C");
    CHECK(t.sent[0][1] == 255);
    CHECK(t.sent[1][1] == 1);
    CHECK(t.sent[2][1] == 2);
}
