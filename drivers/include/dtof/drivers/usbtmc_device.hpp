#pragma once
// A USBTMC instrument session over any transport: messages out
// (DEV_DEP_MSG_OUT, split with EOM on the last transfer), responses in
// (REQUEST_DEV_DEP_MSG_IN / DEV_DEP_MSG_IN, validated; a transfer's payload
// may arrive over several bulk-IN reads and be padded up to wMaxPacketSize -
// 1 bytes), device clear (INITIATE_CLEAR / CHECK_CLEAR_STATUS), abort of a
// timed-out read (INITIATE_ABORT_BULK_IN / CHECK_ABORT_BULK_IN_STATUS) or
// write (INITIATE_ABORT_BULK_OUT / CHECK_ABORT_BULK_OUT_STATUS, clear halt)
// and GET_CAPABILITIES. Every loop is bounded.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scpi_port.hpp"
#include "transport.hpp"
#include "usbtmc_header.hpp"
#include "usbtmc_quirks.hpp"

namespace dtof::drivers {

struct usbtmc_options {
    milliseconds timeout{2000};              ///< per bulk and control transfer
    std::uint32_t read_chunk = 1u << 16;     ///< TransferSize asked per request [bytes]
    std::uint32_t write_chunk = 1u << 16;    ///< payload per DEV_DEP_MSG_OUT transfer [bytes]
    std::size_t max_message_size = 1u << 24; ///< longest message sent or accepted [bytes]
    std::optional<std::uint8_t> term_char;   ///< request TermChar termination (if supported)
    int max_status_polls = 100;              ///< CHECK_*_STATUS requests before giving up
    milliseconds status_poll_interval{5};    ///< wait between PENDING polls
    bool abort_on_timeout = true;            ///< abort the bulk-IN / bulk-OUT transfer that failed
    /// Wait for the end of a transfer whose announced bytes have all come in
    /// full packets (a short or zero-length packet should follow; some
    /// firmware sends neither).
    milliseconds trailer_timeout{20};
    /// Per read while emptying the bulk-IN FIFO during an abort or clear
    /// (Linux usbtmc.c uses 300 ms: data must already be there).
    milliseconds drain_timeout{300};
};

/// GET_CAPABILITIES response (Table 37; USB488 subclass Table 8).
struct usbtmc_capabilities {
    std::uint16_t bcd_usbtmc = 0;
    bool indicator_pulse = false;
    bool talk_only = false;
    bool listen_only = false;
    bool term_char = false;
    std::uint16_t bcd_usb488 = 0;
    std::uint8_t usb488_interface = 0;
    std::uint8_t usb488_device = 0;
};

class usbtmc_device : public scpi_port {
  public:
    usbtmc_device(transport& t, usbtmc_quirks quirks = {}, usbtmc_options options = {});

    /// Sends `message` as is (no terminator added), in one or more transfers.
    void write_raw(std::string_view message);
    /// Receives one whole message (until EOM), as sent by the device.
    std::string read_raw();

    void write(std::string_view message) override;
    std::string read() override;
    std::string describe() const override { return io_->describe(); }

    /// Device clear: discards the device's input and output buffers.
    void clear();
    /// Aborts the Bulk-IN transfer with `btag` (default: the last read's).
    /// STATUS_TRANSFER_NOT_IN_PROGRESS (another transfer, or data left in the
    /// FIFO) drains the FIFO and clears the device, so the next read starts clean.
    void abort_bulk_in(std::optional<std::uint8_t> btag = {});
    /// Aborts the Bulk-OUT transfer with `btag` (default: the last write's):
    /// INITIATE_ABORT_BULK_OUT, CHECK_ABORT_BULK_OUT_STATUS while PENDING, then
    /// the Bulk-OUT halt is cleared (USBTMC 4.2.1.2-4.2.1.3, Linux usbtmc.c).
    void abort_bulk_out(std::optional<std::uint8_t> btag = {});
    usbtmc_capabilities get_capabilities();

    const usbtmc::btag_counter& tags() const { return tags_; }
    /// Continue the bTag sequence after `last` (e.g. to test the wrap-around).
    void set_last_btag(std::uint8_t last) { tags_ = usbtmc::btag_counter(last); }
    const usbtmc_quirks& quirks() const { return quirks_; }
    const usbtmc_options& options() const { return opt_; }
    transport& io() { return *io_; }

  private:
    void send(std::span<const std::uint8_t> frame, std::uint8_t btag);
    std::vector<std::uint8_t> receive(std::size_t max_bytes);
    std::size_t packet_size() const;
    std::size_t trailer_limit() const;
    void drain_bulk_in();
    std::size_t control(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
                        std::uint16_t index, std::span<std::uint8_t> data, const char* name);
    transport* io_;
    usbtmc_quirks quirks_;
    usbtmc_options opt_;
    usbtmc::btag_counter tags_;
    std::uint8_t last_read_tag_ = 0;
    std::uint8_t last_write_tag_ = 0;
};

} // namespace dtof::drivers
