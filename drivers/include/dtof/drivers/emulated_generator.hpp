#pragma once
// An emulated two-channel signal generator behind the transport interface:
// it decodes USBTMC Bulk-OUT framing, executes the SCPI of a chosen dialect
// against per-channel state, queues errors like the real instrument
// (-113,"Undefined header", ...), frames its answers as DEV_DEP_MSG_IN and
// answers the USBTMC class requests. Faults can be injected to exercise
// every error path. Nothing in it blocks: where a real instrument would
// stay silent until the host's timeout, it throws timeout_error at once.
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "scpi_dialect.hpp"
#include "transport.hpp"

namespace dtof::drivers {

/// Faults to inject. Counters are 1-based; 0 disables the fault.
struct emulator_faults {
    int short_read_at = 0; ///< the n-th response's TransferSize claims more bytes than it carries
    int timeout_at = 0;    ///< the n-th bulk IN transfer gets no answer
    int wrong_btag_at = 0; ///< the n-th response carries the wrong bTag
    int lost_at = 0;       ///< the device is gone from the n-th bulk transfer (IN or OUT) on
    double frequency_offset_hz = 0.0; ///< the frequency read back is the set one plus this
    int frequency_offset_channel = 0; ///< apply the offset on this channel only (0: all)
    std::string
        reject_header; ///< a (non-query) command header answered with -222,"Data out of range"
    bool clear_stays_pending = false; ///< CHECK_CLEAR_STATUS answers PENDING forever
};

class emulated_generator : public transport {
  public:
    struct channel_state {
        std::string function = "SIN";
        double frequency_hz = 1000.0;
        double amplitude_vpp = 0.1;
        double offset_v = 0.0;
        double phase_deg = 0.0; ///< generator phase (sine convention)
        bool output = false;
    };

    explicit emulated_generator(generator_family family = generator_family::keysight_trueform,
                                int channels = 2, emulator_faults faults = {});
    ~emulated_generator() override;

    // transport
    void bulk_out(std::span<const std::uint8_t> bytes, milliseconds timeout) override;
    std::vector<std::uint8_t> bulk_in(std::size_t max_bytes, milliseconds timeout) override;
    std::size_t control_in(const control_setup& setup, std::span<std::uint8_t> data,
                           milliseconds timeout) override;
    void clear_halt(bool in) override;
    std::uint8_t bulk_in_endpoint() const override { return 0x81; }
    std::uint8_t bulk_out_endpoint() const override { return 0x02; }
    std::uint8_t interface_number() const override { return 0; }
    std::size_t max_packet_size() const override { return 64; }
    std::string describe() const override;

    // inspection, for tests
    generator_family family() const { return family_; }
    std::string idn() const;
    const channel_state& channel(int n) const;
    int channels() const { return static_cast<int>(channels_.size()); }
    int phase_syncs() const { return phase_syncs_; }
    const std::vector<std::string>& commands() const { return log_; }
    std::size_t queued_errors() const { return errors_.size(); }
    int bulk_in_count() const { return bulk_in_count_; }
    int clears() const { return clears_; }
    int aborts() const { return aborts_; }
    bool lost() const { return lost_; }
    emulator_faults& faults() { return faults_; }
    /// Disconnects the emulated device now (as if unplugged).
    void unplug() { lost_ = true; }

  private:
    struct pending_request {
        std::uint8_t btag = 0;
        std::uint32_t max_size = 0;
    };
    void count_transfer();
    void execute(const std::string& message);
    void execute_one(std::string command);
    void push_error(int code, const std::string& text);
    std::optional<std::string> keysight(const std::vector<std::string>& h, const std::string& args,
                                        bool query);
    std::optional<std::string> rigol(const std::vector<std::string>& h, const std::string& args,
                                     bool query);
    std::optional<std::string> siglent(const std::vector<std::string>& h, const std::string& args,
                                       bool query);
    channel_state* channel_for(const std::string& token, const char* keyword);
    /// The channel an optional leading SOURce<n> names (channel 1 without one) and
    /// the header after it; nullopt (an error queued) for a channel out of range.
    struct source_prefix {
        channel_state* channel;
        int number;
        std::vector<std::string> rest;
    };
    std::optional<source_prefix> strip_source(const std::vector<std::string>& h);
    double read_frequency(int n) const;

    generator_family family_;
    emulator_faults faults_;
    std::vector<channel_state> channels_;
    std::string input_;
    std::string output_;
    std::optional<pending_request> request_;
    std::deque<std::string> errors_;
    std::vector<std::string> log_;
    std::string angle_unit_ = "DEG";
    int transfers_ = 0;
    int bulk_in_count_ = 0;
    int responses_ = 0;
    int phase_syncs_ = 0;
    int clears_ = 0;
    int aborts_ = 0;
    bool lost_ = false;
};

} // namespace dtof::drivers
