#include "dtof/drivers/usbtmc_quirks.hpp"

#include <vector>

namespace dtof::drivers {

namespace {

usbtmc_quirks rigol_single_request() {
    usbtmc_quirks q;
    q.name = "Rigol: one request per message, header-less continuation transfers";
    q.single_request_per_message = true;
    return q;
}

usbtmc_quirks advantest() {
    usbtmc_quirks q;
    q.name = "Advantest/ADCMT: reads of at most 63 bytes, no EOM";
    q.max_transfer_size = 63;
    q.ends_without_eom = true;
    return q;
}

// pyvisa-py pull request #449 (2024-09-21) shows an SDG1062X answering *IDN?
// with TransferSize 52 in a 64-byte transfer followed by 4 more bytes of the
// message (".33R"), and then TransferSize 6 for the last 2 bytes plus zeros.
usbtmc_quirks siglent() {
    usbtmc_quirks q;
    q.name = "Siglent: TransferSize undercounts the bytes of the transfer";
    q.transfer_size_undercounts = true;
    return q;
}

const std::vector<usbtmc_quirk_entry>& table() {
    static const std::vector<usbtmc_quirk_entry> t = {
        {0x1AB1, 0x04CE, rigol_single_request()}, {0x1AB1, 0x0588, rigol_single_request()},
        {0x1334, std::nullopt, advantest()},      {0xF4EC, std::nullopt, siglent()},
        {0xF4ED, std::nullopt, siglent()},
    };
    return t;
}

const usbtmc_quirk_entry* search(std::span<const usbtmc_quirk_entry> entries, std::uint16_t vid,
                                 std::uint16_t pid) {
    for (const auto& e : entries)
        if (e.vendor_id == vid && (!e.product_id || *e.product_id == pid)) return &e;
    return nullptr;
}

} // namespace

std::span<const usbtmc_quirk_entry> builtin_usbtmc_quirks() {
    return table();
}

usbtmc_quirks find_usbtmc_quirks(std::uint16_t vid, std::uint16_t pid,
                                 std::span<const usbtmc_quirk_entry> extra) {
    if (const auto* e = search(extra, vid, pid)) return e->quirks;
    if (const auto* e = search(table(), vid, pid)) return e->quirks;
    return {};
}

} // namespace dtof::drivers
