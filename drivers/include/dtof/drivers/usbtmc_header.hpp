#pragma once
// USBTMC 1.0 bulk framing (USB Test and Measurement Class Specification,
// Revision 1.0, 2003): the 12-byte Bulk-OUT header of DEV_DEP_MSG_OUT and
// REQUEST_DEV_DEP_MSG_IN (Tables 1-4), the Bulk-IN header of DEV_DEP_MSG_IN
// (Tables 8-9), the class requests (Table 15) and their status values
// (Table 16). Pure functions: no I/O, byte-exact, used by the host side
// (usbtmc_device) and the device side (emulated_generator) alike.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace dtof::drivers::usbtmc {

inline constexpr std::size_t header_size = 12;

/// MsgID values (Table 2 and Table 7).
enum msg_id : std::uint8_t {
    dev_dep_msg_out = 1,
    request_dev_dep_msg_in = 2,
    dev_dep_msg_in = 2,
    vendor_specific_out = 126,
    request_vendor_specific_in = 127,
};

/// Class-specific bRequest values (Table 15).
enum request : std::uint8_t {
    initiate_abort_bulk_out = 1,
    check_abort_bulk_out_status = 2,
    initiate_abort_bulk_in = 3,
    check_abort_bulk_in_status = 4,
    initiate_clear = 5,
    check_clear_status = 6,
    get_capabilities = 7,
    indicator_pulse = 64,
};

/// USBTMC_status values (Table 16).
enum status : std::uint8_t {
    status_success = 0x01,
    status_pending = 0x02,
    status_failed = 0x80,
    status_transfer_not_in_progress = 0x81,
    status_split_not_in_progress = 0x82,
    status_split_in_progress = 0x83,
};

/// bTag sequence: 1, 2, ..., 255, 1, ... (never 0, and different from the
/// previous header's bTag, Table 1).
class btag_counter {
  public:
    explicit btag_counter(std::uint8_t last = 0) : last_(last) {}
    std::uint8_t next() {
        last_ = static_cast<std::uint8_t>(last_ == 255 ? 1 : last_ + 1);
        return last_;
    }
    std::uint8_t last() const { return last_; }

  private:
    std::uint8_t last_;
};

/// `n` rounded up to a multiple of 4 (the alignment every Bulk-OUT transfer must have).
constexpr std::size_t padded_size(std::size_t n) {
    return (n + 3) / 4 * 4;
}

/// Header + payload + 0..3 zero bytes of alignment. `eom` sets bit 0 of
/// bmTransferAttributes: the last byte of this transfer ends the message.
std::vector<std::uint8_t> encode_dev_dep_msg_out(std::uint8_t btag,
                                                 std::span<const std::uint8_t> payload, bool eom);

/// The 12-byte request for at most `transfer_size` bytes. With `term_char`,
/// bit 1 (TermCharEnabled) is set and byte 9 holds the character.
std::array<std::uint8_t, header_size>
encode_request_dev_dep_msg_in(std::uint8_t btag, std::uint32_t transfer_size,
                              std::optional<std::uint8_t> term_char = {});

/// A validated DEV_DEP_MSG_IN transfer.
struct dev_dep_response {
    std::uint8_t btag = 0;
    std::uint32_t transfer_size = 0;
    bool eom = false;                  ///< bmTransferAttributes bit 0
    bool term_char = false;            ///< bit 1: the transfer ends with the requested TermChar
    std::vector<std::uint8_t> payload; ///< exactly transfer_size bytes (fewer with allow_short)
};

/// Tolerances for device firmware that bends the rules (see usbtmc_quirks).
struct decode_rules {
    std::size_t trailing_bytes_allowed = 3; ///< alignment bytes after the payload
    bool allow_short = false;               ///< payload continues in header-less transfers
    bool check_reserved_attributes = true;  ///< bits 2-7 of bmTransferAttributes must be 0
    bool check_reserved_bytes = true;       ///< header bytes 3 and 9-11 must be 0 (Table 9)
};

/// Validates one Bulk-IN transfer against the request (bTag, size); throws
/// usbtmc_error naming the broken rule and the bytes seen.
dev_dep_response decode_dev_dep_msg_in(std::span<const std::uint8_t> transfer,
                                       std::uint8_t expected_btag, std::uint32_t requested,
                                       const decode_rules& rules = {});

// --- the device side ----------------------------------------------------------

/// A decoded Bulk-OUT header (what an instrument receives).
struct bulk_out_header {
    std::uint8_t msg_id = 0;
    std::uint8_t btag = 0;
    std::uint32_t transfer_size = 0;
    std::uint8_t attributes = 0;
    std::uint8_t term_char = 0;
};

/// Checks bTag / ~bTag and the reserved bytes (3, and 10-11; 9 is TermChar in
/// a REQUEST_DEV_DEP_MSG_IN and reserved in a DEV_DEP_MSG_OUT); throws usbtmc_error.
bulk_out_header decode_bulk_out_header(std::span<const std::uint8_t> transfer);

/// What an instrument sends back: header (MsgID 2) + payload + alignment.
std::vector<std::uint8_t> encode_dev_dep_msg_in(std::uint8_t btag,
                                                std::span<const std::uint8_t> payload, bool eom);

} // namespace dtof::drivers::usbtmc
