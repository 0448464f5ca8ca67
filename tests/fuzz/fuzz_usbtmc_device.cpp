// The USBTMC host session over a fake transport fed from the input: every
// bulk-IN transfer and control answer comes from the fuzzer, so split,
// padded, short, mis-tagged and endless responses, aborts and clears are all
// reached. Byte 0 picks the quirks, byte 1 the packet and chunk sizes.
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/usbtmc_device.hpp>
#include <dtof/drivers/usbtmc_header.hpp>

#include "fuzz_support.hpp"

namespace {

using namespace dtof::drivers;

struct fed_transport : transport {
    dtof_fuzz::byte_reader& in;
    std::size_t packet;
    std::uint8_t last_tag = 0;
    fed_transport(dtof_fuzz::byte_reader& r, std::size_t p) : in(r), packet(p) {}

    void bulk_out(std::span<const std::uint8_t> b, milliseconds) override {
        if (b.size() >= 2) last_tag = b[1];
    }
    std::vector<std::uint8_t> bulk_in(std::size_t max, milliseconds) override {
        if (in.done()) throw timeout_error("fuzz: no more input");
        const std::uint8_t op = in.u8();
        if (op == 0xFF) throw timeout_error("fuzz: timeout");
        if (op == 0xFE) throw device_lost("fuzz: device lost");
        const std::size_t n = (static_cast<std::size_t>(in.u8()) | in.u8() << 8) % (max + 1);
        const auto s = in.take(n);
        std::vector<std::uint8_t> t(s.begin(), s.end());
        // Odd ops carry the request's bTag, so the fuzzer gets past that check.
        if ((op & 1) && t.size() >= 3) {
            t[1] = last_tag;
            t[2] = static_cast<std::uint8_t>(~last_tag);
        }
        return t;
    }
    std::size_t control_in(const control_setup&, std::span<std::uint8_t> d, milliseconds) override {
        if (in.done()) throw endpoint_stalled(-9, "fuzz: stalled");
        const auto s = in.take(std::min<std::size_t>(in.u8(), d.size()));
        std::copy(s.begin(), s.end(), d.begin());
        return s.size();
    }
    void clear_halt(bool) override {}
    std::uint8_t bulk_in_endpoint() const override { return 0x81; }
    std::uint8_t bulk_out_endpoint() const override { return 0x02; }
    std::uint8_t interface_number() const override { return 0; }
    std::size_t max_packet_size() const override { return packet; }
    std::string describe() const override { return "fuzz transport"; }
};

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    dtof_fuzz::byte_reader in(data, size);
    const std::uint8_t q = in.u8(), sizes = in.u8();
    usbtmc_quirks quirks;
    quirks.single_request_per_message = q & 0x01;
    quirks.ends_without_eom = q & 0x02;
    quirks.transfer_size_undercounts = q & 0x04;
    quirks.check_reserved_attributes = !(q & 0x08);
    quirks.check_reserved_bytes = !(q & 0x10);
    if (q & 0x20) quirks.max_transfer_size = 63;
    static constexpr std::size_t packets[] = {0, 8, 64, 512};
    static constexpr std::uint32_t chunks[] = {1, 52, 64, 4096};
    usbtmc_options o;
    o.timeout = milliseconds(0);
    o.status_poll_interval = milliseconds(0);
    o.trailer_timeout = milliseconds(0);
    o.drain_timeout = milliseconds(0);
    o.max_status_polls = 3;
    o.read_chunk = chunks[(sizes >> 2) & 3];
    o.max_message_size = 1u << 16;
    if (q & 0x40) o.term_char = '\n';
    o.abort_on_timeout = !(q & 0x80);
    fed_transport t(in, packets[sizes & 3]);
    usbtmc_device dev(t, quirks, o);
    for (int i = 0; i < 6 && !in.done(); ++i) {
        try {
            switch (in.u8() % 5) {
            case 0:
            case 1:
                if (dev.query("*IDN?").size() > o.max_message_size) std::abort();
                break;
            case 2:
                dev.clear();
                break;
            case 3:
                (void)dev.get_capabilities();
                break;
            case 4:
                dev.abort_bulk_in();
                break;
            }
        } catch (const driver_error&) {
        }
    }
    return 0;
}
