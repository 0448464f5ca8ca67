#pragma once
// transport over one claimed interface of a real USB device: its first bulk
// IN and bulk OUT endpoints, and control requests on endpoint 0.
#include <cstdint>
#include <memory>
#include <string>

#include "transport.hpp"
#include "usb_device.hpp"

namespace dtof::drivers {

class usb_transport : public transport {
  public:
    /// Opens `info`, claims `interface_number` (detaching a kernel driver such
    /// as usbtmc when `detach_kernel_driver`) and picks its bulk endpoints.
    /// Throws usb_error subclasses, or driver_error when the interface lacks a
    /// bulk IN/OUT pair.
    usb_transport(const usb_context& ctx, const usb_device_info& info,
                  std::uint8_t interface_number, bool detach_kernel_driver = true);

    /// The USBTMC interface (class 0xFE, subclass 0x03) of `info`.
    static std::unique_ptr<usb_transport> open_usbtmc(const usb_context& ctx,
                                                      const usb_device_info& info);

    void bulk_out(std::span<const std::uint8_t> bytes, milliseconds timeout) override;
    std::vector<std::uint8_t> bulk_in(std::size_t max_bytes, milliseconds timeout) override;
    std::size_t control_in(const control_setup& setup, std::span<std::uint8_t> data,
                           milliseconds timeout) override;
    void clear_halt(bool in) override;
    std::uint8_t bulk_in_endpoint() const override { return in_; }
    std::uint8_t bulk_out_endpoint() const override { return out_; }
    std::uint8_t interface_number() const override { return claim_.number(); }
    std::size_t max_packet_size() const override { return max_packet_; }
    std::string describe() const override;

    usb_device& device() { return *device_; }

  private:
    std::unique_ptr<usb_device> device_;
    claimed_interface claim_;
    std::uint8_t in_ = 0;
    std::uint8_t out_ = 0;
    std::size_t max_packet_ = 64;
};

} // namespace dtof::drivers
