#include "dtof/drivers/usbtmc_header.hpp"

#include <cstdio>
#include <string>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers::usbtmc {

namespace {

void put_u32le(std::uint8_t* p, std::uint32_t v) {
    p[0] = static_cast<std::uint8_t>(v);
    p[1] = static_cast<std::uint8_t>(v >> 8);
    p[2] = static_cast<std::uint8_t>(v >> 16);
    p[3] = static_cast<std::uint8_t>(v >> 24);
}

std::uint32_t get_u32le(const std::uint8_t* p) {
    return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
           static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

std::string hex_bytes(std::span<const std::uint8_t> b, std::size_t max = 12) {
    std::string s;
    char buf[4];
    for (std::size_t i = 0; i < b.size() && i < max; ++i) {
        std::snprintf(buf, sizeof buf, "%02X", b[i]);
        if (i) s += ' ';
        s += buf;
    }
    if (b.size() > max) s += " ...";
    return s;
}

[[noreturn]] void fail(usbtmc_error::kind k, const std::string& what,
                       std::span<const std::uint8_t> transfer) {
    throw usbtmc_error(k, "USBTMC DEV_DEP_MSG_IN: " + what + " (received " +
                              std::to_string(transfer.size()) + " bytes: " + hex_bytes(transfer) +
                              ")");
}

} // namespace

std::vector<std::uint8_t> encode_dev_dep_msg_out(std::uint8_t btag,
                                                 std::span<const std::uint8_t> payload, bool eom) {
    std::vector<std::uint8_t> out(padded_size(header_size + payload.size()), 0);
    out[0] = dev_dep_msg_out;
    out[1] = btag;
    out[2] = static_cast<std::uint8_t>(~btag);
    out[3] = 0;
    put_u32le(&out[4], static_cast<std::uint32_t>(payload.size()));
    out[8] = eom ? 0x01 : 0x00;
    for (std::size_t i = 0; i < payload.size(); ++i)
        out[header_size + i] = payload[i];
    return out;
}

std::array<std::uint8_t, header_size>
encode_request_dev_dep_msg_in(std::uint8_t btag, std::uint32_t transfer_size,
                              std::optional<std::uint8_t> term_char) {
    std::array<std::uint8_t, header_size> h{};
    h[0] = request_dev_dep_msg_in;
    h[1] = btag;
    h[2] = static_cast<std::uint8_t>(~btag);
    put_u32le(&h[4], transfer_size);
    h[8] = term_char ? 0x02 : 0x00;
    h[9] = term_char ? *term_char : 0x00;
    return h;
}

dev_dep_response decode_dev_dep_msg_in(std::span<const std::uint8_t> t, std::uint8_t expected_btag,
                                       std::uint32_t requested, const decode_rules& rules) {
    using k = usbtmc_error::kind;
    if (t.size() < header_size)
        fail(k::short_header,
             "expected a 12-byte header, got " + std::to_string(t.size()) + " bytes", t);
    if (t[0] != dev_dep_msg_in)
        fail(k::wrong_msg_id, "MsgID is " + std::to_string(t[0]) + ", expected 2 (DEV_DEP_MSG_IN)",
             t);
    if (t[1] != expected_btag)
        fail(k::btag_mismatch,
             "bTag is " + std::to_string(t[1]) + ", expected " + std::to_string(expected_btag) +
                 " (the request's bTag)",
             t);
    if (t[2] != static_cast<std::uint8_t>(~t[1]))
        fail(k::btag_inverse_mismatch,
             "byte 2 is " + std::to_string(t[2]) +
                 ", expected ~bTag = " + std::to_string(static_cast<std::uint8_t>(~t[1])),
             t);
    if (rules.check_reserved_bytes)
        for (const std::size_t i :
             {std::size_t{3}, std::size_t{9}, std::size_t{10}, std::size_t{11}})
            if (t[i] != 0)
                fail(k::reserved_bytes,
                     "header byte " + std::to_string(i) + " is " + std::to_string(t[i]) +
                         ": bytes 3 and 9-11 are reserved and must be 0",
                     t);
    dev_dep_response m;
    m.btag = t[1];
    m.transfer_size = get_u32le(&t[4]);
    const std::uint8_t attr = t[8];
    if (rules.check_reserved_attributes && (attr & 0xFC) != 0)
        fail(k::reserved_attributes,
             "bmTransferAttributes is " + std::to_string(attr) +
                 ": bits 2-7 are reserved and must be 0",
             t);
    m.eom = (attr & 0x01) != 0;
    m.term_char = (attr & 0x02) != 0;
    if (m.transfer_size > requested)
        fail(k::transfer_size_too_large,
             "TransferSize " + std::to_string(m.transfer_size) + " exceeds the " +
                 std::to_string(requested) + " bytes requested",
             t);
    const std::size_t body = t.size() - header_size;
    if (body < m.transfer_size && !rules.allow_short)
        fail(k::short_payload,
             "TransferSize says " + std::to_string(m.transfer_size) + " bytes but only " +
                 std::to_string(body) + " followed the header",
             t);
    if (body > m.transfer_size + rules.trailing_bytes_allowed)
        fail(k::overlong_payload,
             std::to_string(body) + " bytes followed the header, more than TransferSize " +
                 std::to_string(m.transfer_size) + " plus " +
                 std::to_string(rules.trailing_bytes_allowed) + " alignment bytes",
             t);
    const std::size_t n = body < m.transfer_size ? body : m.transfer_size;
    m.payload.assign(t.begin() + header_size,
                     t.begin() + static_cast<std::ptrdiff_t>(header_size + n));
    return m;
}

bulk_out_header decode_bulk_out_header(std::span<const std::uint8_t> t) {
    using k = usbtmc_error::kind;
    if (t.size() < header_size)
        throw usbtmc_error(k::short_header, "USBTMC Bulk-OUT: " + std::to_string(t.size()) +
                                                " bytes, expected at least a 12-byte header");
    if (t[1] == 0 || t[2] != static_cast<std::uint8_t>(~t[1]))
        throw usbtmc_error(k::btag_inverse_mismatch,
                           "USBTMC Bulk-OUT: bTag " + std::to_string(t[1]) + " / inverse " +
                               std::to_string(t[2]) +
                               " (bTag must be 1..255 and byte 2 its complement)");
    const bool out_message = t[0] == dev_dep_msg_out || t[0] == vendor_specific_out;
    for (const std::size_t i : {std::size_t{3}, std::size_t{9}, std::size_t{10}, std::size_t{11}})
        if (t[i] != 0 && (i != 9 || out_message))
            throw usbtmc_error(k::reserved_bytes,
                               "USBTMC Bulk-OUT: header byte " + std::to_string(i) + " is " +
                                   std::to_string(t[i]) + " but is reserved and must be 0");
    bulk_out_header h;
    h.msg_id = t[0];
    h.btag = t[1];
    h.transfer_size = get_u32le(&t[4]);
    h.attributes = t[8];
    h.term_char = t[9];
    return h;
}

std::vector<std::uint8_t> encode_dev_dep_msg_in(std::uint8_t btag,
                                                std::span<const std::uint8_t> payload, bool eom) {
    std::vector<std::uint8_t> out(padded_size(header_size + payload.size()), 0);
    out[0] = dev_dep_msg_in;
    out[1] = btag;
    out[2] = static_cast<std::uint8_t>(~btag);
    put_u32le(&out[4], static_cast<std::uint32_t>(payload.size()));
    out[8] = eom ? 0x01 : 0x00;
    for (std::size_t i = 0; i < payload.size(); ++i)
        out[header_size + i] = payload[i];
    return out;
}

} // namespace dtof::drivers::usbtmc
