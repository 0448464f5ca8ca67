#pragma once
// An emulated two-channel signal generator behind the transport interface:
// it decodes USBTMC Bulk-OUT framing, executes the SCPI of a chosen dialect
// against per-channel state, queues errors like the real instrument
// (-113,"Undefined header", ...), frames its answers as DEV_DEP_MSG_IN and
// answers the USBTMC class requests. Faults can be injected to exercise
// every error path, and each way real instruments bend the protocol can be
// switched on per test (emulator_behaviour). Nothing in it blocks: where a
// real instrument would stay silent until the host's timeout, it throws
// timeout_error at once.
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
    int bulk_out_timeout_at = 0;      ///< the n-th bulk OUT transfer times out half-received
};

/// How the emulated instrument bends USBTMC and SCPI the way real ones do.
/// Everything is off (an ideal instrument) unless a test switches it on;
/// the model limits and phase resolution are always enforced.
struct emulator_behaviour {
    /// The model *IDN? reports and whose limits apply; empty: 33622A,
    /// DG1062Z or SDG2122X.
    std::string model;
    std::size_t max_packet_size = 64; ///< wMaxPacketSize of the bulk-IN endpoint
    /// Every bulk-IN transfer ends after one packet, so a response arrives as
    /// header + 52 bytes, then the rest (Rigol DG1000Z, Siglent SDG).
    bool split_at_packet = false;
    /// A response filling whole packets gets alignment bytes (4) so its last
    /// packet is short, instead of a zero-length packet.
    bool pad_instead_of_zlp = false;
    /// The Siglent firmware's spelling of the phase-locked mode: MODE accepts
    /// only this one and MODE? answers with it.
    std::string siglent_mode_spelling = "PHASELOCKED";
    /// Powered up the way a previous user left it: burst, sweep and
    /// modulation on, channel coupling and tracking on, 50 ohm loads,
    /// angles in radians, Siglent in independent mode.
    bool leftover_state = false;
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
        double load_ohm = 0.0; ///< 0: high impedance
        bool burst = false;
        bool sweep = false;
        bool modulation = false;
    };

    explicit emulated_generator(generator_family family = generator_family::keysight_trueform,
                                int channels = 2, emulator_faults faults = {},
                                emulator_behaviour behaviour = {});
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
    std::size_t max_packet_size() const override { return behaviour_.max_packet_size; }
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
    /// Bulk transfers so far, IN and OUT (what emulator_faults::lost_at counts).
    int transfers() const { return transfers_; }
    int bulk_out_count() const { return bulk_out_count_; }
    int clears() const { return clears_; }
    int aborts() const { return aborts_; }
    int bulk_out_aborts() const { return aborts_out_; }
    bool coupled() const { return coupling_; }
    bool tracking() const { return tracking_; }
    bool external_reference() const { return external_ref_; }
    bool reference_output() const { return reference_out_; }
    const std::string& angle_unit() const { return angle_unit_; }
    bool phase_locked() const { return phase_locked_; }
    /// The emulated model's maximum sine frequency and phase step.
    double max_sine_hz() const;
    double phase_step_deg() const;
    emulator_behaviour& behaviour() { return behaviour_; }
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
    void reset_state();
    double load_value(const std::string& arg, bool& ok) const;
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
    emulator_behaviour behaviour_;
    std::deque<std::vector<std::uint8_t>> in_fifo_; ///< what each next bulk-IN read returns
    std::uint8_t in_tag_ = 0;                       ///< bTag of the transfer in the FIFO
    int bulk_out_count_ = 0;
    std::optional<std::uint8_t> out_stalled_tag_;
    bool coupling_ = false;
    bool tracking_ = false;
    bool external_ref_ = false;
    bool reference_out_ = false;
    bool phase_locked_ = false;
    int aborts_out_ = 0;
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
