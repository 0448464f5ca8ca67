#include "dtof/drivers/usb_device.hpp"

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>
#include <sys/time.h>

#include <libusb.h>

#include "dtof/drivers/errors.hpp"
#include "dtof/drivers/usb_error_text.hpp"

namespace dtof::drivers {

namespace {

unsigned int timeout_ms(std::chrono::milliseconds t) {
    // libusb treats 0 as "wait forever"; never pass it.
    return t.count() <= 0 ? 1u : static_cast<unsigned int>(t.count());
}

/// The kernel driver bound to interface `n`, read from sysfs ("usbtmc"), or "".
std::string kernel_driver_name(const std::string& port_path, int configuration, int n) {
    if (port_path.empty()) return {};
    std::error_code ec;
    const std::filesystem::path link = "/sys/bus/usb/devices/" + port_path + ":" +
                                       std::to_string(configuration) + "." + std::to_string(n) +
                                       "/driver";
    const auto target = std::filesystem::read_symlink(link, ec);
    if (ec) return {};
    return target.filename().string();
}

/// What the hot-plug callback needs: the device to watch and the flag to raise.
struct hotplug_watch {
    std::atomic<bool> lost{false};
    libusb_device* device = nullptr;
};

int LIBUSB_CALL on_hotplug(libusb_context*, libusb_device* dev, libusb_hotplug_event event,
                           void* user) {
    auto* watch = static_cast<hotplug_watch*>(user);
    if (event == LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT && dev == watch->device) watch->lost.store(true);
    return 0; // stay registered
}

} // namespace

struct usb_device::state {
    const usb_context* ctx = nullptr;
    usb_device_info info;
    libusb_device_handle* handle = nullptr;
    hotplug_watch watch;
    std::atomic<bool>& lost = watch.lost;
    libusb_hotplug_callback_handle hotplug = 0;
    bool hotplug_registered = false;

    usb_operation op(const char* what, int endpoint = -1,
                     std::chrono::milliseconds t = std::chrono::milliseconds{0}) const {
        usb_operation o;
        o.what = what;
        o.device = info.id();
        o.vendor_id = info.vendor_id;
        o.product_id = info.product_id;
        o.endpoint = endpoint;
        o.timeout = t;
        return o;
    }
};

usb_device::usb_device(const usb_context& ctx, const usb_device_info& info)
    : s_(std::make_unique<state>()) {
    s_->ctx = &ctx;
    s_->info = info;
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx.native(), &list);
    if (n < 0) throw_libusb_error(static_cast<int>(n), s_->op("list USB devices"));
    libusb_device* found = nullptr;
    for (ssize_t i = 0; i < n; ++i) {
        libusb_device_descriptor dd{};
        if (libusb_get_bus_number(list[i]) == info.bus &&
            libusb_get_device_address(list[i]) == info.address &&
            libusb_get_device_descriptor(list[i], &dd) == 0 && dd.idVendor == info.vendor_id &&
            dd.idProduct == info.product_id) {
            found = list[i];
            break;
        }
    }
    int rc = LIBUSB_ERROR_NO_DEVICE;
    if (found) rc = libusb_open(found, &s_->handle);
    libusb_free_device_list(list, 1);
    if (rc != 0) {
        s_->handle = nullptr;
        throw_libusb_error(rc, s_->op("open"));
    }
    s_->watch.device = libusb_get_device(s_->handle);
    if (ctx.has_hotplug()) {
        // Events arrive while libusb handles events (inside every transfer);
        // the callback compares the departing device with ours.
        if (libusb_hotplug_register_callback(ctx.native(), LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT,
                                             LIBUSB_HOTPLUG_NO_FLAGS, info.vendor_id,
                                             info.product_id, LIBUSB_HOTPLUG_MATCH_ANY, &on_hotplug,
                                             &s_->watch, &s_->hotplug) == 0)
            s_->hotplug_registered = true;
    }
}

usb_device::~usb_device() {
    if (!s_) return;
    if (s_->hotplug_registered) libusb_hotplug_deregister_callback(s_->ctx->native(), s_->hotplug);
    if (s_->handle) libusb_close(s_->handle);
}

const usb_device_info& usb_device::info() const {
    return s_->info;
}
const usb_context& usb_device::context() const {
    return *s_->ctx;
}
bool usb_device::lost() const {
    return s_->lost.load();
}
libusb_device_handle* usb_device::native() const noexcept {
    return s_->handle;
}

void usb_device::check_alive(const char* what) const {
    if (s_->lost.load())
        throw device_lost(std::string(what) + " on " + s_->info.id() +
                          ": the device was unplugged or reset earlier; reconnect it and start "
                          "again.");
}

void usb_device::fail(int code, const char* what, int endpoint,
                      std::chrono::milliseconds timeout) const {
    if (code == LIBUSB_ERROR_NO_DEVICE) s_->lost.store(true);
    if (code == LIBUSB_ERROR_PIPE && endpoint > 0)
        libusb_clear_halt(s_->handle, static_cast<unsigned char>(endpoint));
    throw_libusb_error(code, s_->op(what, endpoint, timeout));
}

claimed_interface usb_device::claim(std::uint8_t n, bool detach_kernel_driver) {
    check_alive("claim interface");
    int configuration = 1;
    libusb_get_configuration(s_->handle, &configuration);
    bool reattach = false;
    if (detach_kernel_driver && libusb_kernel_driver_active(s_->handle, n) == 1) {
        const int rc = libusb_detach_kernel_driver(s_->handle, n);
        if (rc != 0 && rc != LIBUSB_ERROR_NOT_FOUND) {
            auto op = s_->op("detach the kernel driver from");
            op.interface_number = n;
            op.holder = kernel_driver_name(s_->info.port_path, configuration, n);
            if (rc == LIBUSB_ERROR_NO_DEVICE) s_->lost.store(true);
            throw_libusb_error(rc, op);
        }
        reattach = rc == 0;
    }
    const int rc = libusb_claim_interface(s_->handle, n);
    if (rc != 0) {
        auto op = s_->op("claim");
        op.interface_number = n;
        op.holder = kernel_driver_name(s_->info.port_path, configuration, n);
        if (rc == LIBUSB_ERROR_NO_DEVICE) s_->lost.store(true);
        if (reattach) libusb_attach_kernel_driver(s_->handle, n);
        throw_libusb_error(rc, op);
    }
    return claimed_interface(this, n, reattach);
}

std::size_t usb_device::bulk_out(std::uint8_t endpoint, std::span<const std::uint8_t> bytes,
                                 std::chrono::milliseconds timeout) {
    check_alive("bulk OUT transfer");
    int sent = 0;
    const int rc =
        libusb_bulk_transfer(s_->handle, endpoint, const_cast<unsigned char*>(bytes.data()),
                             static_cast<int>(bytes.size()), &sent, timeout_ms(timeout));
    if (rc != 0) fail(rc, "bulk OUT transfer", endpoint, timeout);
    if (static_cast<std::size_t>(sent) != bytes.size())
        throw usb_error(LIBUSB_ERROR_IO, "bulk OUT transfer on " + s_->info.id() + ": sent " +
                                             std::to_string(sent) + " of " +
                                             std::to_string(bytes.size()) + " bytes");
    return static_cast<std::size_t>(sent);
}

std::vector<std::uint8_t> usb_device::bulk_in(std::uint8_t endpoint, std::size_t max_bytes,
                                              std::chrono::milliseconds timeout) {
    check_alive("bulk IN transfer");
    std::vector<std::uint8_t> buf(max_bytes);
    int got = 0;
    const int rc = libusb_bulk_transfer(s_->handle, endpoint, buf.data(),
                                        static_cast<int>(buf.size()), &got, timeout_ms(timeout));
    // A timeout after some data arrived returns what arrived: the caller's
    // framing check reports the short message with its size.
    if (rc != 0 && !(rc == LIBUSB_ERROR_TIMEOUT && got > 0))
        fail(rc, "bulk IN transfer", endpoint, timeout);
    buf.resize(static_cast<std::size_t>(got));
    return buf;
}

std::size_t usb_device::control_in(const control_setup& setup, std::span<std::uint8_t> data,
                                   std::chrono::milliseconds timeout) {
    check_alive("control transfer");
    const int rc =
        libusb_control_transfer(s_->handle, static_cast<std::uint8_t>(setup.request_type | 0x80),
                                setup.request, setup.value, setup.index, data.data(),
                                static_cast<std::uint16_t>(data.size()), timeout_ms(timeout));
    if (rc < 0) fail(rc, "control IN request", -1, timeout);
    return static_cast<std::size_t>(rc);
}

void usb_device::control_out(const control_setup& setup, std::span<const std::uint8_t> data,
                             std::chrono::milliseconds timeout) {
    check_alive("control transfer");
    const int rc = libusb_control_transfer(
        s_->handle, static_cast<std::uint8_t>(setup.request_type & 0x7f), setup.request,
        setup.value, setup.index, const_cast<unsigned char*>(data.data()),
        static_cast<std::uint16_t>(data.size()), timeout_ms(timeout));
    if (rc < 0) fail(rc, "control OUT request", -1, timeout);
}

void usb_device::clear_halt(std::uint8_t endpoint) {
    check_alive("clear halt");
    const int rc = libusb_clear_halt(s_->handle, endpoint);
    if (rc != 0 && rc != LIBUSB_ERROR_PIPE) fail(rc, "clear halt", endpoint, {});
}

// --- claimed_interface -------------------------------------------------------

claimed_interface::~claimed_interface() {
    release();
}

claimed_interface::claimed_interface(claimed_interface&& o) noexcept
    : device_(o.device_), number_(o.number_), reattach_(o.reattach_) {
    o.device_ = nullptr;
}

claimed_interface& claimed_interface::operator=(claimed_interface&& o) noexcept {
    if (this != &o) {
        release();
        device_ = o.device_;
        number_ = o.number_;
        reattach_ = o.reattach_;
        o.device_ = nullptr;
    }
    return *this;
}

void claimed_interface::release() noexcept {
    if (!device_) return;
    if (!device_->lost()) {
        libusb_release_interface(device_->native(), number_);
        if (reattach_) libusb_attach_kernel_driver(device_->native(), number_);
    }
    device_ = nullptr;
}

// --- async_bulk_transfer -----------------------------------------------------

namespace {
constexpr std::chrono::milliseconds cancel_grace{1000};

void handle_until(libusb_context* ctx, int* completed, std::chrono::steady_clock::time_point end) {
    while (!*completed) {
        const auto now = std::chrono::steady_clock::now();
        if (now >= end) return;
        const auto us = std::chrono::duration_cast<std::chrono::microseconds>(end - now).count();
        timeval tv{};
        tv.tv_sec = static_cast<time_t>(us / 1000000);
        tv.tv_usec = static_cast<suseconds_t>(us % 1000000);
        const int rc = libusb_handle_events_timeout_completed(ctx, &tv, completed);
        if (rc != 0 && rc != LIBUSB_ERROR_INTERRUPTED && rc != LIBUSB_ERROR_TIMEOUT) return;
    }
}
} // namespace

async_bulk_transfer::async_bulk_transfer(usb_device& device, std::uint8_t endpoint,
                                         std::size_t length)
    : device_(&device), endpoint_(endpoint), slot_(new slot) {
    slot_->buffer.resize(length);
    transfer_ = libusb_alloc_transfer(0);
    if (!transfer_) {
        delete slot_;
        throw usb_error(LIBUSB_ERROR_NO_MEM, "allocate a USB transfer: out of memory");
    }
}

async_bulk_transfer::~async_bulk_transfer() {
    if (in_flight_) cancel_and_drain();
    if (!in_flight_) {
        libusb_free_transfer(transfer_);
        delete slot_;
        return;
    }
    // libusb never gave the transfer back: it may still write into the
    // buffer and will call on_complete. The slot stays allocated and marked,
    // and on_complete frees it and the transfer; user_data points at the
    // slot, never at this object.
    slot_->abandoned = true;
}

void LIBUSB_CALL async_bulk_transfer::on_complete(libusb_transfer* t) {
    auto* s = static_cast<slot*>(t->user_data);
    s->completed = 1;
    if (s->abandoned) {
        libusb_free_transfer(t);
        delete s;
    }
}

void async_bulk_transfer::submit(std::chrono::milliseconds timeout,
                                 std::span<const std::uint8_t> out) {
    if (in_flight_) throw driver_error("async bulk transfer: submitted twice before completion");
    device_->check_alive("submit bulk transfer");
    auto& buffer = slot_->buffer;
    if ((endpoint_ & 0x80) == 0) {
        if (out.size() > buffer.size()) buffer.resize(out.size());
        std::memcpy(buffer.data(), out.data(), out.size());
        buffer.resize(out.size());
    }
    timeout_ = timeout;
    slot_->completed = 0;
    libusb_fill_bulk_transfer(transfer_, device_->native(), endpoint_, buffer.data(),
                              static_cast<int>(buffer.size()), &async_bulk_transfer::on_complete,
                              slot_, timeout_ms(timeout));
    const int rc = libusb_submit_transfer(transfer_);
    if (rc != 0) device_->fail(rc, "submit bulk transfer", endpoint_, timeout);
    in_flight_ = true;
}

void async_bulk_transfer::cancel_and_drain() noexcept {
    libusb_cancel_transfer(transfer_);
    handle_until(device_->context().native(), &slot_->completed,
                 std::chrono::steady_clock::now() + cancel_grace);
    if (slot_->completed) in_flight_ = false;
}

std::vector<std::uint8_t> async_bulk_transfer::wait(std::chrono::milliseconds max_wait) {
    if (!in_flight_) throw driver_error("async bulk transfer: wait() without submit()");
    handle_until(device_->context().native(), &slot_->completed,
                 std::chrono::steady_clock::now() + max_wait);
    if (!slot_->completed) {
        cancel_and_drain();
        auto op = device_->s_->op("asynchronous bulk transfer", endpoint_, max_wait);
        if (in_flight_)
            throw timeout_error(explain_libusb_error(LIBUSB_ERROR_TIMEOUT, op) +
                                " The cancelled transfer was not returned by libusb within " +
                                std::to_string(cancel_grace.count()) + " ms.");
        throw_libusb_error(LIBUSB_ERROR_TIMEOUT, op);
    }
    in_flight_ = false;
    switch (transfer_->status) {
    case LIBUSB_TRANSFER_COMPLETED: {
        std::vector<std::uint8_t> out;
        if (endpoint_ & 0x80)
            out.assign(slot_->buffer.begin(), slot_->buffer.begin() + transfer_->actual_length);
        return out;
    }
    case LIBUSB_TRANSFER_TIMED_OUT:
    case LIBUSB_TRANSFER_CANCELLED:
        device_->fail(LIBUSB_ERROR_TIMEOUT, "asynchronous bulk transfer", endpoint_, timeout_);
    case LIBUSB_TRANSFER_STALL:
        device_->fail(LIBUSB_ERROR_PIPE, "asynchronous bulk transfer", endpoint_, timeout_);
    case LIBUSB_TRANSFER_NO_DEVICE:
        device_->fail(LIBUSB_ERROR_NO_DEVICE, "asynchronous bulk transfer", endpoint_, timeout_);
    case LIBUSB_TRANSFER_OVERFLOW:
        device_->fail(LIBUSB_ERROR_OVERFLOW, "asynchronous bulk transfer", endpoint_, timeout_);
    default:
        device_->fail(LIBUSB_ERROR_IO, "asynchronous bulk transfer", endpoint_, timeout_);
    }
}

} // namespace dtof::drivers
