#pragma once
// An open USB device: RAII handle, claimed interfaces, synchronous and
// asynchronous bulk transfers with timeouts, control transfers, and hot-unplug
// detection. Once the device is gone (LIBUSB_ERROR_NO_DEVICE or a hot-plug
// "left" event) every call throws device_lost instead of waiting.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "transport.hpp"
#include "usb_context.hpp"

struct libusb_device_handle;
struct libusb_transfer;

namespace dtof::drivers {

class usb_device;

/// A claimed interface; releases it (and re-attaches a kernel driver that was
/// detached for it) on destruction.
class claimed_interface {
  public:
    claimed_interface() = default;
    ~claimed_interface();
    claimed_interface(const claimed_interface&) = delete;
    claimed_interface& operator=(const claimed_interface&) = delete;
    claimed_interface(claimed_interface&& other) noexcept;
    claimed_interface& operator=(claimed_interface&& other) noexcept;

    std::uint8_t number() const { return number_; }
    bool active() const { return device_ != nullptr; }
    void release() noexcept;

  private:
    friend class usb_device;
    claimed_interface(usb_device* d, std::uint8_t n, bool reattach)
        : device_(d), number_(n), reattach_(reattach) {}
    usb_device* device_ = nullptr;
    std::uint8_t number_ = 0;
    bool reattach_ = false;
};

class usb_device {
  public:
    /// Opens the device `info` describes (found again by bus and address).
    /// Throws usb_error (usb_access_denied with the udev rule, ...), or
    /// device_lost if it is no longer on the bus.
    usb_device(const usb_context& ctx, const usb_device_info& info);
    ~usb_device();
    // Claimed interfaces, transfers and the hot-plug callback refer to this
    // object: it stays where it was constructed (hold it in a unique_ptr to move it).
    usb_device(const usb_device&) = delete;
    usb_device& operator=(const usb_device&) = delete;

    const usb_device_info& info() const;
    const usb_context& context() const;
    /// True once the device was unplugged or reported LIBUSB_ERROR_NO_DEVICE.
    bool lost() const;

    /// Claims `interface_number`, detaching a kernel driver (usbtmc) first when
    /// `detach_kernel_driver`; throws usb_busy naming the holder otherwise.
    claimed_interface claim(std::uint8_t interface_number, bool detach_kernel_driver = true);

    /// Sends `bytes`; returns the number sent (all of them, or it throws).
    std::size_t bulk_out(std::uint8_t endpoint, std::span<const std::uint8_t> bytes,
                         std::chrono::milliseconds timeout);
    /// One bulk IN transfer of at most `max_bytes`.
    std::vector<std::uint8_t> bulk_in(std::uint8_t endpoint, std::size_t max_bytes,
                                      std::chrono::milliseconds timeout);
    /// Device-to-host control transfer; returns bytes received.
    std::size_t control_in(const control_setup& setup, std::span<std::uint8_t> data,
                           std::chrono::milliseconds timeout);
    /// Host-to-device control transfer.
    void control_out(const control_setup& setup, std::span<const std::uint8_t> data,
                     std::chrono::milliseconds timeout);
    void clear_halt(std::uint8_t endpoint);

    libusb_device_handle* native() const noexcept;

  private:
    friend class claimed_interface;
    friend class async_bulk_transfer;
    struct state;
    void check_alive(const char* what) const;
    [[noreturn]] void fail(int code, const char* what, int endpoint,
                           std::chrono::milliseconds timeout) const;
    std::unique_ptr<state> s_;
};

/// One asynchronous bulk transfer (libusb_submit_transfer). wait() processes
/// USB events for at most the given time; when the time runs out the transfer
/// is cancelled and timeout_error is thrown. The destructor cancels a transfer
/// still in flight and waits a bounded time for libusb to give it back; if
/// libusb still holds it, the buffer and the completion state it points to
/// are handed over to the completion callback, which frees them (and the
/// transfer) whenever libusb finally returns it, so no callback ever touches
/// freed memory.
class async_bulk_transfer {
  public:
    /// A transfer on `endpoint` (IN if bit 7 is set) with a buffer of `length` bytes.
    async_bulk_transfer(usb_device& device, std::uint8_t endpoint, std::size_t length);
    ~async_bulk_transfer();
    async_bulk_transfer(const async_bulk_transfer&) = delete;
    async_bulk_transfer& operator=(const async_bulk_transfer&) = delete;

    /// Submits the transfer; for OUT endpoints `out` is copied into the buffer.
    void submit(std::chrono::milliseconds timeout, std::span<const std::uint8_t> out = {});
    /// Waits for completion; returns the received bytes (IN) or an empty vector (OUT).
    std::vector<std::uint8_t> wait(std::chrono::milliseconds max_wait);
    bool in_flight() const { return in_flight_; }

  private:
    /// What libusb's callback may touch: outlives this object when abandoned.
    struct slot {
        std::vector<std::uint8_t> buffer;
        int completed = 0;
        bool abandoned = false;
    };
    static void on_complete(libusb_transfer* t);
    void cancel_and_drain() noexcept;
    usb_device* device_;
    std::uint8_t endpoint_;
    slot* slot_ = nullptr;
    libusb_transfer* transfer_ = nullptr;
    bool in_flight_ = false;
    std::chrono::milliseconds timeout_{0};
};

} // namespace dtof::drivers
