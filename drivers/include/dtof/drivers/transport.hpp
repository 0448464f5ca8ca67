#pragma once
// The byte pipe USBTMC runs over: bulk OUT, bulk IN and control transfers of
// one USB interface. A real device (usb_transport) and the emulated
// instrument (emulated_generator) both implement it, so the USBTMC and SCPI
// layers are tested without hardware.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace dtof::drivers {

using std::chrono::milliseconds;

/// The 8-byte SETUP packet of a control transfer, without wLength (the data
/// buffer's size is wLength). bmRequestType bit 7 set means device-to-host.
struct control_setup {
    std::uint8_t request_type = 0; ///< bmRequestType
    std::uint8_t request = 0;      ///< bRequest
    std::uint16_t value = 0;       ///< wValue
    std::uint16_t index = 0;       ///< wIndex (interface number or endpoint address)
};

/// bmRequestType values (USB 2.0, 9.3): direction | type | recipient.
inline constexpr std::uint8_t request_in_class_interface = 0xA1;
inline constexpr std::uint8_t request_in_class_endpoint = 0xA2;

class transport {
  public:
    virtual ~transport() = default;

    /// Sends all of `bytes` on the bulk OUT endpoint; throws timeout_error,
    /// device_lost, endpoint_stalled or usb_error.
    virtual void bulk_out(std::span<const std::uint8_t> bytes, milliseconds timeout) = 0;

    /// Receives one bulk IN transfer of at most `max_bytes` (it ends early on a
    /// short packet). Throws like bulk_out; a transfer that times out with no
    /// data throws timeout_error.
    virtual std::vector<std::uint8_t> bulk_in(std::size_t max_bytes, milliseconds timeout) = 0;

    /// Device-to-host control transfer into `data` (wLength = data.size());
    /// returns the number of bytes received.
    virtual std::size_t control_in(const control_setup& setup, std::span<std::uint8_t> data,
                                   milliseconds timeout) = 0;

    /// Clears a halt (stall) on the bulk OUT (`in == false`) or bulk IN endpoint.
    virtual void clear_halt(bool in) = 0;

    /// Endpoint addresses and interface number, for class requests addressed to them.
    virtual std::uint8_t bulk_in_endpoint() const = 0;
    virtual std::uint8_t bulk_out_endpoint() const = 0;
    virtual std::uint8_t interface_number() const = 0;
    /// wMaxPacketSize of the bulk IN endpoint [bytes].
    virtual std::size_t max_packet_size() const { return 64; }

    /// "0957:2807 bus 1 address 4" or "emulated Keysight 33522B", for messages.
    virtual std::string describe() const = 0;
};

} // namespace dtof::drivers
