#pragma once
// Instrument firmware that bends USBTMC 1.0, and how the host bends with it.
// The built-in table follows python-usbtmc (python-ivi/python-usbtmc,
// usbtmc/usbtmc.py: RIGOL_QUIRK_PIDS and the Advantest handling).
//
// The hook: pass your own entries to find_usbtmc_quirks (or set
// usbtmc_quirks directly on usbtmc_device). Entries given by the caller are
// searched before the built-in ones, so they override them; an entry
// without a product id matches every product of that vendor.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace dtof::drivers {

struct usbtmc_quirks {
    std::string name = "standard USBTMC 1.0";
    /// One REQUEST_DEV_DEP_MSG_IN per message: the device sends the header
    /// only in the first transfer and continues with header-less transfers
    /// until TransferSize bytes have come (Rigol DS1000Z/DS1000E firmware).
    bool single_request_per_message = false;
    /// Largest TransferSize to request or send per transfer; 0 = no extra limit.
    std::uint32_t max_transfer_size = 0;
    /// The device never sets EOM: each response transfer is a whole message.
    bool ends_without_eom = false;
    /// Alignment bytes accepted after a Bulk-IN payload (the spec pads to 4).
    std::size_t trailing_bytes_allowed = 3;
    /// TransferSize counts fewer bytes than the transfer carries: bytes past it
    /// that are not all zero are message data, and the message is as long as
    /// the TransferSize fields add up to (Siglent SDG1062X, pyvisa-py #449).
    bool transfer_size_undercounts = false;
    /// Reject responses with reserved bmTransferAttributes bits set.
    bool check_reserved_attributes = true;
    /// Reject responses whose reserved header bytes (3, 9, 10, 11) are not 0.
    bool check_reserved_bytes = true;
};

struct usbtmc_quirk_entry {
    std::uint16_t vendor_id = 0;
    std::optional<std::uint16_t> product_id; ///< empty: every product of the vendor
    usbtmc_quirks quirks;
};

/// The built-in table (Rigol oscilloscopes 1AB1:04CE and 1AB1:0588, Advantest
/// 1334:*, Siglent F4EC:* and F4ED:*). Split and padded responses need no
/// entry: every device's are assembled.
std::span<const usbtmc_quirk_entry> builtin_usbtmc_quirks();

/// Quirks for a device: the first match in `extra`, then in the built-in
/// table, else the standard behaviour.
usbtmc_quirks find_usbtmc_quirks(std::uint16_t vendor_id, std::uint16_t product_id,
                                 std::span<const usbtmc_quirk_entry> extra = {});

} // namespace dtof::drivers
