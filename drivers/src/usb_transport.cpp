#include "dtof/drivers/usb_transport.hpp"

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

usb_transport::usb_transport(const usb_context& ctx, const usb_device_info& info,
                             std::uint8_t interface_number, bool detach_kernel_driver)
    : device_(std::make_unique<usb_device>(ctx, info)) {
    const usb_interface_info* itf = nullptr;
    for (const auto& i : info.interfaces)
        if (i.number == interface_number && i.alt_setting == 0) itf = &i;
    if (!itf)
        throw driver_error(info.id() + ": no interface " + std::to_string(interface_number) +
                           " in the active configuration");
    for (const auto& ep : itf->endpoints) {
        if (!ep.is_bulk()) continue;
        if (ep.is_in() && in_ == 0) {
            in_ = ep.address;
            max_packet_ = ep.max_packet_size ? ep.max_packet_size : 64;
        } else if (!ep.is_in() && out_ == 0) {
            out_ = ep.address;
        }
    }
    if (in_ == 0 || out_ == 0)
        throw driver_error(info.id() + ", interface " + std::to_string(interface_number) +
                           ": expected one bulk IN and one bulk OUT endpoint");
    claim_ = device_->claim(interface_number, detach_kernel_driver);
}

std::unique_ptr<usb_transport> usb_transport::open_usbtmc(const usb_context& ctx,
                                                          const usb_device_info& info) {
    const auto* itf = info.find_interface(usbtmc_interface_class, usbtmc_interface_subclass);
    if (!itf)
        throw driver_error(info.id() +
                           ": no USBTMC interface (class 0xFE, subclass 0x03); it is not a "
                           "USB Test and Measurement Class instrument");
    return std::make_unique<usb_transport>(ctx, info, itf->number);
}

void usb_transport::bulk_out(std::span<const std::uint8_t> bytes, milliseconds timeout) {
    device_->bulk_out(out_, bytes, timeout);
}

std::vector<std::uint8_t> usb_transport::bulk_in(std::size_t max_bytes, milliseconds timeout) {
    return device_->bulk_in(in_, max_bytes, timeout);
}

std::size_t usb_transport::control_in(const control_setup& setup, std::span<std::uint8_t> data,
                                      milliseconds timeout) {
    return device_->control_in(setup, data, timeout);
}

void usb_transport::clear_halt(bool in) {
    device_->clear_halt(in ? in_ : out_);
}

std::string usb_transport::describe() const {
    const auto& i = device_->info();
    std::string s = i.id();
    if (!i.product.empty()) s = i.manufacturer + " " + i.product + " " + s;
    return s;
}

} // namespace dtof::drivers
