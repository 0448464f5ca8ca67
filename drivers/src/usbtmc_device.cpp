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
        const std::uint8_t tag = tags_.next();
        const auto frame = usbtmc::encode_dev_dep_msg_out(
            tag, std::span<const std::uint8_t>(bytes + done, n), eom);
        send(frame, tag);
        done += n;
    }
}

void usbtmc_device::send(std::span<const std::uint8_t> frame, std::uint8_t btag) {
    last_write_tag_ = btag;
    try {
        io_->bulk_out(frame, opt_.timeout);
    } catch (const device_lost&) {
        throw;
    } catch (const usbtmc_error&) {
        throw;
    } catch (const driver_error& e) {
        // A timed-out or stalled Bulk-OUT leaves the device mid-message: abort
        // it so the next message is parsed from a fresh header.
        if (!opt_.abort_on_timeout) throw;
        std::string note = "; the transfer was aborted";
        try {
            abort_bulk_out(btag);
        } catch (const device_lost&) {
            throw;
        } catch (const driver_error& a) {
            note = "; aborting it failed too: " + std::string(a.what());
        }
        const std::string what =
            std::string(e.what()) + " [USBTMC write, bTag " + std::to_string(btag) + note + "]";
        if (dynamic_cast<const timeout_error*>(&e)) throw timeout_error(what);
        throw driver_error(what);
    }
}

std::vector<std::uint8_t> usbtmc_device::receive(std::size_t max_bytes) {
    try {
        return io_->bulk_in(round_up(max_bytes, packet_size()), opt_.timeout);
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

std::size_t usbtmc_device::packet_size() const {
    return std::max<std::size_t>(1, io_->max_packet_size());
}

std::size_t usbtmc_device::trailer_limit() const {
    // The spec pads a transfer to 4 bytes; devices that avoid a zero-length
    // packet pad up to wMaxPacketSize - 1 bytes instead (Linux usbtmc.c,
    // usbtmc_generic_read with USBTMC_FLAG_IGNORE_TRAILER).
    return std::max(quirks_.trailing_bytes_allowed, packet_size() - 1);
}

std::string usbtmc_device::read_raw() {
    std::string out;
    const std::size_t mps = packet_size();
    const std::size_t trailer_max = trailer_limit();
    const usbtmc::decode_rules rules{trailer_max, true, quirks_.check_reserved_attributes,
                                     quirks_.check_reserved_bytes};
    // Sum of the TransferSize fields (the message length for firmware whose
    // TransferSize undercounts the bytes of its own transfer).
    std::size_t declared = 0;
    // Each iteration either ends the message or adds at least one byte, and
    // the message is bounded, so this loop is bounded too.
    for (;;) {
        last_read_tag_ = tags_.next();
        const auto req =
            usbtmc::encode_request_dev_dep_msg_in(last_read_tag_, opt_.read_chunk, opt_.term_char);
        send(req, last_read_tag_);
        const auto t = receive(usbtmc::header_size + opt_.read_chunk + trailer_max);
        auto m = usbtmc::decode_dev_dep_msg_in(t, last_read_tag_, opt_.read_chunk, rules);
        std::string payload(m.payload.begin(), m.payload.end());
        std::vector<std::uint8_t> trailer(
            t.begin() + static_cast<std::ptrdiff_t>(usbtmc::header_size + m.payload.size()),
            t.end());
        // A transfer ends with a short packet (USBTMC 3.3). Until TransferSize
        // bytes have come, the rest arrives in header-less transfers (Rigol
        // DG1000Z: header + 52 bytes, then the rest), as pyvisa-py reads it.
        std::size_t last = t.size();
        while (payload.size() < m.transfer_size) {
            const std::size_t need = m.transfer_size - payload.size();
            std::vector<std::uint8_t> more;
            try {
                more = receive(need + trailer_max);
            } catch (const timeout_error& e) {
                throw usbtmc_error(usbtmc_error::kind::short_payload,
                                   io_->describe() + ": TransferSize " +
                                       std::to_string(m.transfer_size) + " but only " +
                                       std::to_string(payload.size()) +
                                       " bytes came before the timeout (" + e.what() + ")");
            }
            if (more.empty())
                throw usbtmc_error(usbtmc_error::kind::short_payload,
                                   io_->describe() + ": TransferSize " +
                                       std::to_string(m.transfer_size) +
                                       " but the transfer ended "
                                       "after " +
                                       std::to_string(payload.size()) + " bytes");
            const std::size_t n = std::min(need, more.size());
            payload.append(more.begin(), more.begin() + static_cast<std::ptrdiff_t>(n));
            trailer.insert(trailer.end(), more.begin() + static_cast<std::ptrdiff_t>(n),
                           more.end());
            last = more.size();
        }
        // All announced bytes are here but the last packet was full: the
        // transfer is not over until a short packet (alignment bytes) or a
        // zero-length packet. A device that sends neither (pyvisa-py #463) is
        // waited for only briefly.
        if (last % mps == 0 && last != 0 && !quirks_.single_request_per_message) {
            try {
                const auto more =
                    io_->bulk_in(round_up(trailer_max + 1, mps), opt_.trailer_timeout);
                trailer.insert(trailer.end(), more.begin(), more.end());
            } catch (const timeout_error&) {
            }
        }
        if (trailer.size() > trailer_max)
            throw usbtmc_error(usbtmc_error::kind::overlong_payload,
                               io_->describe() + ": " + std::to_string(trailer.size()) +
                                   " bytes followed TransferSize " +
                                   std::to_string(m.transfer_size) + ", more than the " +
                                   std::to_string(trailer_max) + " alignment bytes a " +
                                   std::to_string(mps) + "-byte endpoint may pad with");
        out += payload;
        declared += m.transfer_size;
        if (quirks_.transfer_size_undercounts &&
            std::any_of(trailer.begin(), trailer.end(), [](std::uint8_t b) { return b != 0; }))
            out.append(trailer.begin(), trailer.end());
        if (quirks_.single_request_per_message)
            m.eom = true; // such devices report the whole message in one request
        if (out.size() > opt_.max_message_size)
            throw usbtmc_error(usbtmc_error::kind::message_too_long,
                               io_->describe() + ": response exceeds " +
                                   std::to_string(opt_.max_message_size) + " bytes without EOM");
        if (m.eom || quirks_.ends_without_eom) {
            if (quirks_.transfer_size_undercounts && out.size() > declared) out.resize(declared);
            return out;
        }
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
    const std::size_t chunk = round_up(usbtmc::header_size + opt_.read_chunk, packet_size());
    for (int i = 0; i < opt_.max_status_polls; ++i) {
        std::vector<std::uint8_t> got;
        try {
            got = io_->bulk_in(chunk, opt_.drain_timeout);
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
    // FAILED: no transfer in progress and the FIFO is empty, nothing to do.
    if (s[0] == usbtmc::status_failed) return;
    // TRANSFER_NOT_IN_PROGRESS: a transfer with another bTag is in progress, or
    // none is but the FIFO still holds data (Linux usbtmc.c returns -ENOMSG
    // for it). Either way stale bytes would be read as the next response:
    // empty the FIFO and clear the device.
    if (s[0] == usbtmc::status_transfer_not_in_progress) {
        drain_bulk_in();
        clear();
        return;
    }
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

void usbtmc_device::abort_bulk_out(std::optional<std::uint8_t> btag) {
    const std::uint8_t tag = btag.value_or(last_write_tag_);
    std::uint8_t s[8] = {};
    control(request_in_class_endpoint, usbtmc::initiate_abort_bulk_out, tag,
            io_->bulk_out_endpoint(), std::span<std::uint8_t>(s, 2), "INITIATE_ABORT_BULK_OUT");
    if (s[0] == usbtmc::status_success) {
        bool done = false;
        for (int i = 0; i < opt_.max_status_polls && !done; ++i) {
            control(request_in_class_endpoint, usbtmc::check_abort_bulk_out_status, 0,
                    io_->bulk_out_endpoint(), std::span<std::uint8_t>(s, 8),
                    "CHECK_ABORT_BULK_OUT_STATUS");
            if (s[0] == usbtmc::status_success) {
                done = true;
            } else if (s[0] == usbtmc::status_pending) {
                std::this_thread::sleep_for(opt_.status_poll_interval);
            } else {
                throw usbtmc_error(usbtmc_error::kind::request_failed,
                                   io_->describe() + ": CHECK_ABORT_BULK_OUT_STATUS returned " +
                                       status_name(s[0]));
            }
        }
        if (!done)
            throw usbtmc_error(usbtmc_error::kind::still_pending,
                               io_->describe() + ": abort of the Bulk-OUT transfer with bTag " +
                                   std::to_string(tag) + " still PENDING after " +
                                   std::to_string(opt_.max_status_polls) + " polls");
    } else if (s[0] != usbtmc::status_failed && s[0] != usbtmc::status_transfer_not_in_progress) {
        throw usbtmc_error(usbtmc_error::kind::request_failed,
                           io_->describe() + ": INITIATE_ABORT_BULK_OUT returned " +
                               status_name(s[0]));
    }
    // After an abort (or when the transfer was no longer in progress) the
    // endpoint may still be halted by the failed transfer: clear it.
    io_->clear_halt(false);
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
