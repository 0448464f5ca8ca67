#pragma once
// libusb error codes turned into messages that say what to do about them.
#include <chrono>
#include <cstdint>
#include <string>

namespace dtof::drivers {

/// What was being done when libusb failed; every field is optional.
struct usb_operation {
    std::string what;            ///< "claim interface", "bulk IN transfer", ...
    std::string device;          ///< "0957:2807 (bus 1, address 4)"
    std::uint16_t vendor_id = 0; ///< 0 when unknown
    std::uint16_t product_id = 0;
    int interface_number = -1;
    int endpoint = -1;
    std::chrono::milliseconds timeout{0};
    std::string holder; ///< the kernel driver holding the interface, if known ("usbtmc")
};

/// The message for libusb error `code` (LIBUSB_ERROR_*) during `op`.
std::string explain_libusb_error(int code, const usb_operation& op);

/// Throws the exception class matching `code`: usb_access_denied, usb_busy,
/// endpoint_stalled, timeout_error, device_lost, or usb_error.
[[noreturn]] void throw_libusb_error(int code, const usb_operation& op);

} // namespace dtof::drivers
