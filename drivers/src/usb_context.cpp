#include "dtof/drivers/usb_context.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <sys/time.h>
#include <utility>

#include <libusb.h>

#include "dtof/drivers/errors.hpp"
#include "dtof/drivers/usb_error_text.hpp"

namespace dtof::drivers {

namespace {

std::string hex4(std::uint16_t v) {
    char b[8];
    std::snprintf(b, sizeof b, "%04x", v);
    return b;
}

std::string port_path_of(libusb_device* dev) {
    std::uint8_t ports[8];
    const int n = libusb_get_port_numbers(dev, ports, 8);
    if (n <= 0) return {};
    std::string s = std::to_string(libusb_get_bus_number(dev)) + "-";
    for (int i = 0; i < n; ++i) {
        if (i) s += ".";
        s += std::to_string(ports[i]);
    }
    return s;
}

void read_interfaces(libusb_device* dev, usb_device_info& out) {
    libusb_config_descriptor* cfg = nullptr;
    if (libusb_get_active_config_descriptor(dev, &cfg) != 0 || !cfg) {
        cfg = nullptr;
        if (libusb_get_config_descriptor(dev, 0, &cfg) != 0 || !cfg) return;
    }
    std::unique_ptr<libusb_config_descriptor, decltype(&libusb_free_config_descriptor)> guard(
        cfg, &libusb_free_config_descriptor);
    for (int i = 0; i < cfg->bNumInterfaces; ++i) {
        const libusb_interface& itf = cfg->interface[i];
        for (int a = 0; a < itf.num_altsetting; ++a) {
            const libusb_interface_descriptor& d = itf.altsetting[a];
            usb_interface_info info;
            info.number = d.bInterfaceNumber;
            info.alt_setting = d.bAlternateSetting;
            info.interface_class = d.bInterfaceClass;
            info.interface_subclass = d.bInterfaceSubClass;
            info.interface_protocol = d.bInterfaceProtocol;
            for (int e = 0; e < d.bNumEndpoints; ++e) {
                const libusb_endpoint_descriptor& ep = d.endpoint[e];
                info.endpoints.push_back({ep.bEndpointAddress, ep.bmAttributes, ep.wMaxPacketSize});
            }
            out.interfaces.push_back(std::move(info));
        }
    }
}

std::string read_string(libusb_device_handle* h, std::uint8_t index) {
    if (index == 0) return {};
    unsigned char buf[256];
    const int n = libusb_get_string_descriptor_ascii(h, index, buf, sizeof buf);
    if (n <= 0) return {};
    return std::string(reinterpret_cast<const char*>(buf), static_cast<std::size_t>(n));
}

} // namespace

std::string usb_device_info::id() const {
    return hex4(vendor_id) + ":" + hex4(product_id) + " (bus " + std::to_string(bus) +
           ", address " + std::to_string(address) + ")";
}

const usb_interface_info*
usb_device_info::find_interface(std::uint8_t interface_class,
                                std::optional<std::uint8_t> subclass) const {
    for (const auto& i : interfaces)
        if (i.interface_class == interface_class &&
            (!subclass || i.interface_subclass == *subclass))
            return &i;
    return nullptr;
}

bool usb_match::matches(const usb_device_info& d) const {
    if (vendor_id && d.vendor_id != *vendor_id) return false;
    if (product_id && d.product_id != *product_id) return false;
    if (interface_class || interface_subclass) {
        bool any = false;
        for (const auto& i : d.interfaces)
            any = any || ((!interface_class || i.interface_class == *interface_class) &&
                          (!interface_subclass || i.interface_subclass == *interface_subclass));
        if (!any) return false;
    }
    return true;
}

usb_context::usb_context() {
    const int rc = libusb_init(&ctx_);
    if (rc != 0) {
        ctx_ = nullptr;
        usb_operation op;
        op.what = "initialise libusb";
        throw_libusb_error(rc, op);
    }
}

usb_context::~usb_context() {
    if (ctx_) libusb_exit(ctx_);
}

usb_context::usb_context(usb_context&& other) noexcept : ctx_(std::exchange(other.ctx_, nullptr)) {}

usb_context& usb_context::operator=(usb_context&& other) noexcept {
    if (this != &other) {
        if (ctx_) libusb_exit(ctx_);
        ctx_ = std::exchange(other.ctx_, nullptr);
    }
    return *this;
}

std::vector<usb_device_info> usb_context::enumerate(const usb_match& match,
                                                    bool read_strings) const {
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx_, &list);
    if (n < 0) {
        usb_operation op;
        op.what = "list USB devices";
        throw_libusb_error(static_cast<int>(n), op);
    }
    std::unique_ptr<libusb_device*, void (*)(libusb_device**)> guard(
        list, [](libusb_device** l) { libusb_free_device_list(l, 1); });

    std::vector<usb_device_info> out;
    for (ssize_t i = 0; i < n; ++i) {
        libusb_device* dev = list[i];
        libusb_device_descriptor dd{};
        if (libusb_get_device_descriptor(dev, &dd) != 0) continue;
        usb_device_info info;
        info.bus = libusb_get_bus_number(dev);
        info.address = libusb_get_device_address(dev);
        info.port_path = port_path_of(dev);
        info.vendor_id = dd.idVendor;
        info.product_id = dd.idProduct;
        info.bcd_device = dd.bcdDevice;
        info.device_class = dd.bDeviceClass;
        read_interfaces(dev, info);
        if (!match.matches(info)) continue;
        if (read_strings) {
            libusb_device_handle* h = nullptr;
            const int rc = libusb_open(dev, &h);
            if (rc == 0 && h) {
                info.manufacturer = read_string(h, dd.iManufacturer);
                info.product = read_string(h, dd.iProduct);
                info.serial_number = read_string(h, dd.iSerialNumber);
                libusb_close(h);
            } else {
                usb_operation op;
                op.what = "read the device strings";
                op.device = info.id();
                op.vendor_id = info.vendor_id;
                op.product_id = info.product_id;
                info.strings_note = explain_libusb_error(rc, op);
            }
        }
        out.push_back(std::move(info));
    }
    return out;
}

bool usb_context::has_hotplug() const {
    return libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0;
}

void usb_context::handle_events(std::chrono::milliseconds max_wait) const {
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(max_wait).count();
    timeval tv{};
    tv.tv_sec = static_cast<time_t>(us / 1000000);
    tv.tv_usec = static_cast<suseconds_t>(us % 1000000);
    const int rc = libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
    if (rc != 0 && rc != LIBUSB_ERROR_INTERRUPTED) {
        usb_operation op;
        op.what = "handle USB events";
        throw_libusb_error(rc, op);
    }
}

} // namespace dtof::drivers
