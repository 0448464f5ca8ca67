#pragma once
// The two-channel signal generator of the prototype: channel 1 drives the
// light source at f_g, channel 2 the sensor modulation at the subframe's
// frequency and phase, both sines, phase-locked by the instrument's phase
// sync. It starts from a known state (*RST, *CLS, burst, sweep, modulation,
// coupling and tracking off, load, units, reference clock), refuses a plan
// beyond the model's published limits before sending anything, and after
// every configuration reads the error queue (where there is one) and reads
// back frequency, phase, waveform, amplitude, offset, load and output state;
// any queued error or mismatch throws.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "scpi_dialect.hpp"
#include "scpi_port.hpp"

namespace dtof::drivers {

struct generator_options {
    /// Largest |f T - n| / n accepted for a programmed or read-back frequency
    /// f, with n = k or l the integer periods per exposure T. A read-back
    /// printed more coarsely than this is judged to its printed resolution.
    double orthogonality_tolerance = 1e-9;
    /// Largest read-back phase error [deg] (or the printed resolution, if coarser).
    double phase_tolerance_deg = 0.01;
    /// Bound on error-queue reads after one configuration step.
    int max_error_entries = 32;
    /// Number of output channels to set up (most instruments: 2).
    int channels = 2;
    /// The load the amplitudes are meant for (default: high impedance).
    output_load load = output_load::high_z;
    /// The 10 MHz timebase (default: the instrument's own).
    reference_clock reference = reference_clock::internal;
    /// Drive the 10 MHz reference output where the instrument switches it.
    bool reference_output = false;
    /// Highest sine frequency accepted [Hz]; 0: the model's (limits_for).
    /// For a model the table does not know, which otherwise gets the
    /// family's lowest limit.
    double max_sine_hz = 0.0;
    /// Send *RST and *CLS before the setup (off: keep the front-panel state
    /// except what the setup sets).
    bool reset = true;
};

/// One channel of one configuration step.
struct channel_program {
    int channel = 1;
    sine_setting sine;
    /// The frequency must make whole periods per exposure (an orthogonal
    /// plan). false: any frequency (a calibration sweep's offset), read back
    /// against the frequency set.
    bool whole_periods = true;
};

/// What a channel reads back.
struct channel_readback {
    readback_value frequency_hz;
    readback_value phase_deg;
};

class signal_generator {
  public:
    /// Identifies the instrument (*IDN?), picks its dialect, sends the setup
    /// commands and checks the error queue.
    explicit signal_generator(scpi_port& port, generator_options options = {});
    /// With a given dialect (no identification needed to choose one).
    signal_generator(scpi_port& port, std::unique_ptr<scpi_dialect> dialect,
                     generator_options options = {});

    const instrument_identity& identity() const { return id_; }
    const scpi_dialect& dialect() const { return *dialect_; }
    const generator_options& options() const { return opt_; }
    /// The model's limits used for the plan check and the read-back tolerance.
    const model_limits& limits() const { return limits_; }
    /// "Keysight 33622A on ... (reference internal, load high-Z)".
    std::string describe() const;

    /// Programs `channels` for an exposure of `exposure_s` seconds and verifies
    /// them. Throws dtof::plan_error before sending anything when a frequency
    /// is not an integer number of periods per exposure (and its
    /// channel_program asks for whole periods); instrument_error for
    /// a queued error; readback_mismatch for a read-back beyond tolerance.
    void program(std::span<const channel_program> channels, double exposure_s);

    /// Phase sync of all channels (the common phase origin), then *OPC? as a
    /// barrier (it returns after the instrument has acted), then an error check.
    void sync_phase();

    /// Reads the error queue until empty; throws instrument_error listing the
    /// entries (with `context` saying what was just done).
    void check_errors(const std::string& context);

    channel_readback read_back(int channel);

    /// Sends one command (no check) / one query.
    void send(const std::string& command);
    std::string ask(const std::string& query);

  private:
    void init_limits();
    void setup();
    void verify(const channel_program& p, double exposure_s);
    void run_checks(const std::vector<state_check>& checks, const std::string& context);
    void barrier(const std::string& context);
    scpi_port* port_;
    std::unique_ptr<scpi_dialect> dialect_;
    generator_options opt_;
    instrument_identity id_;
    model_limits limits_;
    std::vector<int> enabled_;
};

} // namespace dtof::drivers
