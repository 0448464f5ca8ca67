// The USBTMC header decoders on one transfer: host side (DEV_DEP_MSG_IN,
// under each rule set) and device side (Bulk-OUT headers).
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/usbtmc_header.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace dtof::drivers;
    if (size < 2) return 0;
    const std::uint8_t flags = data[0];
    const std::span<const std::uint8_t> t(data + 1, size - 1);
    usbtmc::decode_rules rules;
    rules.trailing_bytes_allowed = flags & 0x01 ? 63 : 3;
    rules.allow_short = flags & 0x02;
    rules.check_reserved_attributes = !(flags & 0x04);
    rules.check_reserved_bytes = !(flags & 0x08);
    const std::uint32_t requested = flags & 0x10 ? 64 : 1u << 16;
    const std::uint8_t tag = t.size() > 1 ? t[1] : 1;
    try {
        const auto m = usbtmc::decode_dev_dep_msg_in(t, tag, requested, rules);
        if (m.payload.size() > m.transfer_size || m.transfer_size > requested) std::abort();
        if (m.payload.size() + usbtmc::header_size > t.size()) std::abort();
    } catch (const usbtmc_error&) {
    }
    try {
        (void)usbtmc::decode_bulk_out_header(t);
    } catch (const usbtmc_error&) {
    }
    return 0;
}
