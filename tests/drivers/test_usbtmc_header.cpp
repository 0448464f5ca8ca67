// USBTMC 1.0 framing, byte for byte against headers written out by hand from
// the specification's tables (Table 1: bTag rules; Table 3: DEV_DEP_MSG_OUT;
// Table 4: REQUEST_DEV_DEP_MSG_IN; Table 9: DEV_DEP_MSG_IN).
#include <doctest/doctest.h>

#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/usbtmc_header.hpp>

#include <string>
#include <vector>

using namespace dtof::drivers;
using bytes = std::vector<std::uint8_t>;

namespace {
bytes of(const std::string& s) {
    return bytes(s.begin(), s.end());
}

usbtmc_error::kind reason_of(const bytes& t, std::uint8_t tag, std::uint32_t requested) {
    try {
        usbtmc::decode_dev_dep_msg_in(t, tag, requested);
    } catch (const usbtmc_error& e) {
        return e.reason();
    }
    FAIL("the malformed response was accepted");
    return usbtmc_error::kind::request_failed;
}
} // namespace

TEST_CASE("DEV_DEP_MSG_OUT for *IDN? with bTag 1") {
    const bytes expected = {0x01, 0x01, 0xFE, 0x00, 0x06, 0x00, 0x00, 0x00, 0x01, 0x00,
                            0x00, 0x00, 0x2A, 0x49, 0x44, 0x4E, 0x3F, 0x0A, 0x00, 0x00};
    CHECK(usbtmc::encode_dev_dep_msg_out(1, of("*IDN?\n"), true) == expected);
}

TEST_CASE("DEV_DEP_MSG_OUT without EOM and with a large TransferSize") {
    // 300 bytes = 0x012C little-endian; bTag 0x5B, inverse 0xA4 (the spec's example).
    const bytes payload(300, 'x');
    const auto f = usbtmc::encode_dev_dep_msg_out(0x5B, payload, false);
    const bytes head(f.begin(), f.begin() + 12);
    CHECK(head == bytes{0x01, 0x5B, 0xA4, 0x00, 0x2C, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});
    CHECK(f.size() == 312);
}

TEST_CASE("REQUEST_DEV_DEP_MSG_IN header") {
    const auto h = usbtmc::encode_request_dev_dep_msg_in(2, 1024);
    CHECK(bytes(h.begin(), h.end()) ==
          bytes{0x02, 0x02, 0xFD, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});
    const auto t = usbtmc::encode_request_dev_dep_msg_in(0xFF, 0x01020304, std::uint8_t{'\n'});
    CHECK(bytes(t.begin(), t.end()) ==
          bytes{0x02, 0xFF, 0x00, 0x00, 0x04, 0x03, 0x02, 0x01, 0x02, 0x0A, 0x00, 0x00});
}

TEST_CASE("bTag cycles 1..255 and wraps to 1, never 0") {
    usbtmc::btag_counter c;
    CHECK(c.next() == 1);
    CHECK(c.next() == 2);
    usbtmc::btag_counter w(254);
    CHECK(w.next() == 255);
    CHECK(w.next() == 1);
    usbtmc::btag_counter full;
    for (int i = 0; i < 1000; ++i)
        CHECK(full.next() != 0);
}

TEST_CASE("alignment padding of 0 to 3 zero bytes") {
    // payload length -> total transfer length, written out: 12 + n rounded up to 4.
    const std::pair<std::size_t, std::size_t> cases[] = {
        {4, 16}, {5, 20}, {6, 20}, {7, 20}, {8, 20}};
    for (auto [n, total] : cases) {
        const auto f = usbtmc::encode_dev_dep_msg_out(1, bytes(n, 0xAA), true);
        CHECK(f.size() == total);
        for (std::size_t i = 12 + n; i < f.size(); ++i)
            CHECK(f[i] == 0x00);
        CHECK(f[12 + n - 1] == 0xAA);
    }
}

TEST_CASE("a valid DEV_DEP_MSG_IN is decoded") {
    const bytes t = {0x02, 0x07, 0xF8, 0x00, 0x02, 0x00, 0x00, 0x00,
                     0x01, 0x00, 0x00, 0x00, '1',  '\n', 0x00, 0x00};
    const auto m = usbtmc::decode_dev_dep_msg_in(t, 7, 64);
    CHECK(m.eom);
    CHECK(m.transfer_size == 2);
    CHECK(m.payload == of("1\n"));
    // Same without EOM: a partial message.
    bytes partial = t;
    partial[8] = 0x00;
    CHECK_FALSE(usbtmc::decode_dev_dep_msg_in(partial, 7, 64).eom);
}

TEST_CASE("every malformed DEV_DEP_MSG_IN is rejected with its reason") {
    using k = usbtmc_error::kind;
    const bytes good = {0x02, 0x04, 0xFB, 0x00, 0x04, 0x00, 0x00, 0x00,
                        0x01, 0x00, 0x00, 0x00, 'a',  'b',  'c',  '\n'};
    CHECK_NOTHROW(usbtmc::decode_dev_dep_msg_in(good, 4, 4));

    CHECK(reason_of(bytes(good.begin(), good.begin() + 11), 4, 64) == k::short_header);
    bytes b = good;
    b[0] = 0x01;
    CHECK(reason_of(b, 4, 64) == k::wrong_msg_id);
    CHECK(reason_of(good, 5, 64) == k::btag_mismatch);
    b = good;
    b[2] = 0x00;
    CHECK(reason_of(b, 4, 64) == k::btag_inverse_mismatch);
    CHECK(reason_of(good, 4, 3) == k::transfer_size_too_large);
    b = good;
    b[4] = 0x08; // claims 8 bytes, carries 4
    CHECK(reason_of(b, 4, 64) == k::short_payload);
    b = good;
    b[4] = 0x01; // claims 1 byte, followed by 3 alignment bytes: allowed
    CHECK_NOTHROW(usbtmc::decode_dev_dep_msg_in(b, 4, 64));
    bytes longer = good;
    longer.insert(longer.end(), {0, 0, 0, 0});
    longer[4] = 0x01; // 1 byte + 7 more
    CHECK(reason_of(longer, 4, 64) == k::overlong_payload);
    b = good;
    b[8] = 0x05; // EOM plus a reserved bit
    CHECK(reason_of(b, 4, 64) == k::reserved_attributes);
}

TEST_CASE("the device side decodes what the host encodes") {
    const auto f = usbtmc::encode_dev_dep_msg_out(9, of("FREQ?"), true);
    const auto h = usbtmc::decode_bulk_out_header(f);
    CHECK(h.msg_id == 1);
    CHECK(h.btag == 9);
    CHECK(h.transfer_size == 5);
    CHECK(h.attributes == 1);
    bytes bad = f;
    bad[2] = 0x00;
    CHECK_THROWS_AS(usbtmc::decode_bulk_out_header(bad), usbtmc_error);
    const auto r = usbtmc::encode_dev_dep_msg_in(3, of("OK"), true);
    CHECK(r == bytes{0x02, 0x03, 0xFC, 0x00, 0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 'O',
                     'K', 0x00, 0x00});
}
