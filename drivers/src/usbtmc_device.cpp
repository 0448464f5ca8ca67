#include "dtof/drivers/usbtmc_device.hpp"

#include <algorithm>
#include <thread>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

namespace {

std::size_t round_up(std::size_t n, std::size_t m) {
    return m == 0 ? n : (n + m - 1) / m * m;
}

const char* status_name(std::uint8_t s) {
    switch (s) {
    case usbtmc::status_success:
        return "STATUS_SUCCESS";
    case usbtmc::status_pending:
        return "STATUS_PENDING";
    case usbtmc::status_failed:
        return "STATUS_FAILED";
    case usbtmc::status_transfer_not_in_progress:
        return "STATUS_TRANSFER_NOT_IN_PROGRESS";
    case usbtmc::status_split_not_in_progress:
        return "STATUS_SPLIT_NOT_IN_PROGRESS";
    case usbtmc::status_split_in_progress:
        return "STATUS_SPLIT_IN_PROGRESS";
    default:
        return "an unknown status";
    }
}

std::string strip_terminator(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r'))
        s.pop_back();
    return s;
}

} // namespace

usbtmc_device::usbtmc_device(transport& t, usbtmc_quirks quirks, usbtmc_options options)
    : io_(&t), quirks_(std::move(quirks)), opt_(options) {
    if (quirks_.max_transfer_size != 0) {
        opt_.read_chunk = std::min(opt_.read_chunk, quirks_.max_transfer_size);
        opt_.write_chunk = std::min(opt_.write_chunk, quirks_.max_transfer_size);
    }
    if (opt_.read_chunk == 0 || opt_.write_chunk == 0)
        throw driver_error("usbtmc_device: read_chunk and write_chunk must be at least 1 byte");
}

void usbtmc_device::write_raw(std::string_view message) {
    if (message.empty()) return; // TransferSize must be > 0 (Table 3)
    if (message.size() > opt_.max_message_size)
        throw usbtmc_error(usbtmc_error::kind::message_too_long,
                           io_->describe() + ": message of " + std::to_string(message.size()) +
                               " bytes exceeds the limit of " +
                               std::to_string(opt_.max_message_size));
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(message.data());
    std::size_t done = 0;
    while (done < message.size()) {
        const std::size_t n = std::min<std::size_t>(opt_.write_chunk, message.size() - done);
        const bool eom = done + n == message.size();
        const auto frame = usbtmc::encode_dev_dep_msg_out(
            tags_.next(), std::span<const std::uint8_t>(bytes + done, n), eom);
        io_->bulk_out(frame, opt_.timeout);
        done += n;
    }
}

std::vector<std::uint8_t> usbtmc_device::receive(std::size_t max_bytes) {
    try {
        return io_->bulk_in(round_up(max_bytes, io_->max_packet_size()), opt_.timeout);
    } catch (const timeout_error& e) {
        if (opt_.abort_on_timeout) {
            try {
                abort_bulk_in(last_read_tag_);
            } catch (const device_lost&) {
                throw;
            } catch (const driver_error&) {
                // The timeout is the error to report; a failed abort adds nothing actionable.
            }
        }
        throw timeout_error(std::string(e.what()) + " [USBTMC read, bTag " +
                            std::to_string(last_read_tag_) + "; the pending transfer was aborted]");
    }
}

std::string usbtmc_device::read_raw() {
    std::string out;
    const usbtmc::decode_rules rules{quirks_.trailing_bytes_allowed,
                                     quirks_.single_request_per_message,
                                     quirks_.check_reserved_attributes};
    // Each iteration either ends the message or adds at least one byte, and
    // the message is bounded, so this loop is bounded too.
    for (;;) {
        last_read_tag_ = tags_.next();
        const auto req =
            usbtmc::encode_request_dev_dep_msg_in(last_read_tag_, opt_.read_chunk, opt_.term_char);
        io_->bulk_out(req, opt_.timeout);
        const auto t =
            receive(usbtmc::header_size + opt_.read_chunk + quirks_.trailing_bytes_allowed);
        auto m = usbtmc::decode_dev_dep_msg_in(t, last_read_tag_, opt_.read_chunk, rules);
        out.append(m.payload.begin(), m.payload.end());
        if (quirks_.single_request_per_message) {
            std::size_t remaining = m.transfer_size - m.payload.size();
            while (remaining > 0) {
                const auto more = receive(remaining + quirks_.trailing_bytes_allowed);
                if (more.empty())
                    throw usbtmc_error(usbtmc_error::kind::short_payload,
                                       io_->describe() + ": continuation transfer was empty with " +
                                           std::to_string(remaining) + " bytes still expected");
                const std::size_t n = std::min(remaining, more.size());
                out.append(more.begin(), more.begin() + static_cast<std::ptrdiff_t>(n));
                remaining -= n;
            }
            m.eom = true; // such devices report the whole message in one request
        }
        if (out.size() > opt_.max_message_size)
            throw usbtmc_error(usbtmc_error::kind::message_too_long,
                               io_->describe() + ": response exceeds " +
                                   std::to_string(opt_.max_message_size) + " bytes without EOM");
        if (m.eom || quirks_.ends_without_eom) return out;
        if (m.transfer_size == 0)
            throw usbtmc_error(
                usbtmc_error::kind::missing_eom,
                io_->describe() +
                    ": empty DEV_DEP_MSG_IN without EOM; the message would never end");
    }
}

void usbtmc_device::write(std::string_view message) {
    if (!message.empty() && message.back() == '\n') {
        write_raw(message);
    } else {
        std::string m(message);
        m += '\n';
        write_raw(m);
    }
}

std::string usbtmc_device::read() {
    return strip_terminator(read_raw());
}

std::size_t usbtmc_device::control(std::uint8_t request_type, std::uint8_t request,
                                   std::uint16_t value, std::uint16_t index,
                                   std::span<std::uint8_t> data, const char* name) {
    const std::size_t n =
        io_->control_in({request_type, request, value, index}, data, opt_.timeout);
    if (n < 1)
        throw usbtmc_error(usbtmc_error::kind::request_failed,
                           io_->describe() + ": " + name + " returned no status byte");
    return n;
}

void usbtmc_device::drain_bulk_in() {
    // Reads until a short transfer (the device FIFO is empty); a timeout
    // means there was nothing left. Bounded by max_status_polls reads.
    const std::size_t chunk =
        round_up(usbtmc::header_size + opt_.read_chunk, io_->max_packet_size());
    for (int i = 0; i < opt_.max_status_polls; ++i) {
        std::vector<std::uint8_t> got;
        try {
            got = io_->bulk_in(chunk, opt_.timeout);
        } catch (const timeout_error&) {
            return;
        }
        if (got.size() < chunk) return;
    }
}

void usbtmc_device::clear() {
    std::uint8_t s[2] = {0, 0};
    control(request_in_class_interface, usbtmc::initiate_clear, 0, io_->interface_number(),
            std::span<std::uint8_t>(s, 1), "INITIATE_CLEAR");
    if (s[0] != usbtmc::status_success)
        throw usbtmc_error(usbtmc_error::kind::request_failed,
                           io_->describe() + ": INITIATE_CLEAR returned " + status_name(s[0]));
    for (int i = 0; i < opt_.max_status_polls; ++i) {
        control(request_in_class_interface, usbtmc::check_clear_status, 0, io_->interface_number(),
                std::span<std::uint8_t>(s, 2), "CHECK_CLEAR_STATUS");
        if (s[0] == usbtmc::status_success) {
            // The host must clear the Bulk-OUT halt after a clear (USBTMC 4.2.1.6).
            io_->clear_halt(false);
            return;
        }
        if (s[0] != usbtmc::status_pending)
            throw usbtmc_error(usbtmc_error::kind::request_failed,
                               io_->describe() + ": CHECK_CLEAR_STATUS returned " +
                                   status_name(s[0]));
        if (s[1] & 0x01)
            drain_bulk_in(); // bmClear.D0: Bulk-IN FIFO holds data
        else
            std::this_thread::sleep_for(opt_.status_poll_interval);
    }
    throw usbtmc_error(usbtmc_error::kind::still_pending,
                       io_->describe() + ": device clear still PENDING after " +
                           std::to_string(opt_.max_status_polls) +
                           " CHECK_CLEAR_STATUS requests; power-cycle the instrument");
}

void usbtmc_device::abort_bulk_in(std::optional<std::uint8_t> btag) {
    const std::uint8_t tag = btag.value_or(last_read_tag_);
    std::uint8_t s[8] = {};
    control(request_in_class_endpoint, usbtmc::initiate_abort_bulk_in, tag, io_->bulk_in_endpoint(),
            std::span<std::uint8_t>(s, 2), "INITIATE_ABORT_BULK_IN");
    // FAILED: nothing in progress and the FIFO is empty; TRANSFER_NOT_IN_PROGRESS:
    // the transfer in progress has another bTag. Neither leaves anything to abort.
    if (s[0] == usbtmc::status_failed || s[0] == usbtmc::status_transfer_not_in_progress) return;
    if (s[0] != usbtmc::status_success)
        throw usbtmc_error(usbtmc_error::kind::request_failed,
                           io_->describe() + ": INITIATE_ABORT_BULK_IN returned " +
                               status_name(s[0]));
    drain_bulk_in();
    for (int i = 0; i < opt_.max_status_polls; ++i) {
        control(request_in_class_endpoint, usbtmc::check_abort_bulk_in_status, 0,
                io_->bulk_in_endpoint(), std::span<std::uint8_t>(s, 8),
                "CHECK_ABORT_BULK_IN_STATUS");
        if (s[0] == usbtmc::status_success) return;
        if (s[0] != usbtmc::status_pending)
            throw usbtmc_error(usbtmc_error::kind::request_failed,
                               io_->describe() + ": CHECK_ABORT_BULK_IN_STATUS returned " +
                                   status_name(s[0]));
        if (s[1] & 0x01)
            drain_bulk_in(); // bmAbortBulkIn.D0: FIFO holds data
        else
            std::this_thread::sleep_for(opt_.status_poll_interval);
    }
    throw usbtmc_error(usbtmc_error::kind::still_pending,
                       io_->describe() + ": abort of bTag " + std::to_string(tag) +
                           " still PENDING after " + std::to_string(opt_.max_status_polls) +
                           " polls");
}

usbtmc_capabilities usbtmc_device::get_capabilities() {
    std::uint8_t b[24] = {};
    const std::size_t n = control(request_in_class_interface, usbtmc::get_capabilities, 0,
                                  io_->interface_number(), b, "GET_CAPABILITIES");
    if (b[0] != usbtmc::status_success)
        throw usbtmc_error(usbtmc_error::kind::request_failed,
                           io_->describe() + ": GET_CAPABILITIES returned " + status_name(b[0]));
    if (n < 6)
        throw usbtmc_error(usbtmc_error::kind::request_failed,
                           io_->describe() + ": GET_CAPABILITIES returned " + std::to_string(n) +
                               " bytes, expected 24");
    usbtmc_capabilities c;
    c.bcd_usbtmc = static_cast<std::uint16_t>(b[2] | b[3] << 8);
    c.indicator_pulse = b[4] & 0x04;
    c.talk_only = b[4] & 0x02;
    c.listen_only = b[4] & 0x01;
    c.term_char = b[5] & 0x01;
    if (n >= 16) {
        c.bcd_usb488 = static_cast<std::uint16_t>(b[12] | b[13] << 8);
        c.usb488_interface = b[14];
        c.usb488_device = b[15];
    }
    return c;
}

} // namespace dtof::drivers
