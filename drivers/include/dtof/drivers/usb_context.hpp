#pragma once
// The libusb session and device enumeration. One usb_context owns one
// libusb_context for its lifetime; enumeration returns plain descriptors
// (copies, no libusb handles) so a list can outlive the bus state it
// describes.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct libusb_context;

namespace dtof::drivers {

struct usb_endpoint_info {
    std::uint8_t address = 0;    ///< bEndpointAddress (bit 7: IN)
    std::uint8_t attributes = 0; ///< bmAttributes (bits 0-1: transfer type)
    std::uint16_t max_packet_size = 0;
    bool is_in() const { return (address & 0x80) != 0; }
    bool is_bulk() const { return (attributes & 0x03) == 0x02; }
    bool is_interrupt() const { return (attributes & 0x03) == 0x03; }
};

struct usb_interface_info {
    std::uint8_t number = 0;
    std::uint8_t alt_setting = 0;
    std::uint8_t interface_class = 0;
    std::uint8_t interface_subclass = 0;
    std::uint8_t interface_protocol = 0;
    std::vector<usb_endpoint_info> endpoints;
};

/// USB Test and Measurement Class: interface class 0xFE (application
/// specific), subclass 0x03 (USBTMC 1.0, Table 43); protocol 1 is USB488.
inline constexpr std::uint8_t usbtmc_interface_class = 0xFE;
inline constexpr std::uint8_t usbtmc_interface_subclass = 0x03;

struct usb_device_info {
    std::uint8_t bus = 0;
    std::uint8_t address = 0;
    std::string port_path; ///< "1-2.3" (sysfs name), empty if unknown
    std::uint16_t vendor_id = 0;
    std::uint16_t product_id = 0;
    std::uint16_t bcd_device = 0;
    std::uint8_t device_class = 0;
    std::vector<usb_interface_info> interfaces;
    std::string manufacturer; ///< empty when unreadable (see strings_note)
    std::string product;
    std::string serial_number;
    std::string strings_note; ///< why the strings could not be read, empty otherwise

    /// "0957:2807 (bus 1, address 4)".
    std::string id() const;
    /// The first interface of that class (and subclass, if given), or nullptr.
    const usb_interface_info* find_interface(std::uint8_t interface_class,
                                             std::optional<std::uint8_t> subclass = {}) const;
};

/// Which devices to list; an empty field matches anything.
struct usb_match {
    std::optional<std::uint16_t> vendor_id;
    std::optional<std::uint16_t> product_id;
    std::optional<std::uint8_t> interface_class;
    std::optional<std::uint8_t> interface_subclass;
    bool matches(const usb_device_info& d) const;
};

class usb_context {
  public:
    /// Initialises libusb. Throws usb_error with what to check when it cannot
    /// (no usbfs in a container, no permission on /dev/bus/usb).
    usb_context();
    ~usb_context();
    usb_context(const usb_context&) = delete;
    usb_context& operator=(const usb_context&) = delete;
    usb_context(usb_context&& other) noexcept;
    usb_context& operator=(usb_context&& other) noexcept;

    /// Devices matching `match`, with their interfaces. With `read_strings`,
    /// each matching device is opened briefly to read its manufacturer,
    /// product and serial strings; a device that cannot be opened keeps empty
    /// strings and a `strings_note` saying why.
    std::vector<usb_device_info> enumerate(const usb_match& match = {},
                                           bool read_strings = true) const;

    /// Whether libusb delivers hot-plug events on this platform.
    bool has_hotplug() const;

    /// Processes pending USB events (completions, hot-plug), waiting at most `max_wait`.
    void handle_events(std::chrono::milliseconds max_wait) const;

    libusb_context* native() const noexcept { return ctx_; }

  private:
    libusb_context* ctx_ = nullptr;
};

} // namespace dtof::drivers
