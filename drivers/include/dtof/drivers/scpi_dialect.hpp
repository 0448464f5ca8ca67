#pragma once
// SCPI command strings of the supported two-channel generators, as plain
// string builders (no I/O), so each dialect is checked without a device.
//
// Phase convention. The model's references are cosines, cos(2 pi f t + psi)
// (model.md, Conventions); a generator's sine at phase p (degrees) is
// sin(2 pi f t + p) = cos(2 pi f t + p - 90 deg) after the phase sync. So a
// channel is programmed at p = psi + 90 deg, wrapped into [0, 360): the
// illumination (psi = 0) then is exactly cos(2 pi f_g t) and every sensor
// reference cos(2 pi f t + psi), with t = 0 at the sync.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dtof::drivers {

/// One sine output.
struct sine_setting {
    double frequency_hz = 0.0;
    double amplitude_vpp = 1.0; ///< peak-to-peak [V]
    double offset_v = 0.0;      ///< DC offset [V]
    double phase_rad = 0.0;     ///< model phase psi of cos(2 pi f t + psi) [rad]
};

/// A family of generators sharing one SCPI dialect, named as in the dialect
/// registry (dialect_registry.hpp): "keysight", "rigol", "siglent", or any
/// dialect added there. The built-in ones have names below.
class generator_family {
  public:
    constexpr generator_family() = default;
    constexpr explicit generator_family(std::string_view name) : name_(name) {}
    /// The registry name ("keysight"); also the NAME of --generator emulated:NAME.
    constexpr std::string_view name() const { return name_; }
    friend constexpr bool operator==(generator_family, generator_family) = default;

    static const generator_family keysight_trueform; ///< Keysight/Agilent 33500B, 33600A
    static const generator_family rigol_dg1000z;     ///< Rigol DG1000Z
    static const generator_family siglent_sdg;       ///< Siglent SDG X series

  private:
    std::string_view name_ = "keysight";
};

inline constexpr generator_family generator_family::keysight_trueform{"keysight"};
inline constexpr generator_family generator_family::rigol_dg1000z{"rigol"};
inline constexpr generator_family generator_family::siglent_sdg{"siglent"};

/// The load the amplitude is calibrated for: the instrument doubles its
/// open-circuit voltage for high impedance. The prototype drives the
/// high-impedance inputs of the light driver and the sensor modulation, so
/// high_z is the default; set fifty_ohm when the cable is terminated.
enum class output_load { high_z, fifty_ohm };

/// The 10 MHz timebase: the instrument's own, or one fed to its reference
/// input (to lock two generators, or a generator to the camera's clock).
enum class reference_clock { internal, external };

/// What every configuration starts from (sent after *RST and *CLS).
struct instrument_setup {
    int channels = 2;
    output_load load = output_load::high_z;
    reference_clock reference = reference_clock::internal;
    /// Drive the 10 MHz reference output (to clock a second generator or the
    /// camera). Siglent switches it (ROSC 10MOUT,ON); the Keysight 33500B
    /// rear-panel 10 MHz Out and the Rigol DG1000Z [10MHz In/Out] connector
    /// have no command for it (see drivers/README.md).
    bool reference_output = false;
};

/// Published limits of one model (datasheets; see drivers/README.md for the
/// check at first power-up).
struct model_limits {
    std::string model;                 ///< as matched, e.g. "33522B"
    double max_sine_hz = 0.0;          ///< highest sine frequency [Hz]
    double phase_resolution_deg = 0.0; ///< smallest phase step the instrument keeps [deg]
};

/// One read-back check: the query, and a judge returning what is wrong with
/// the answer (nothing when it is right).
struct state_check {
    std::string query;
    std::function<std::optional<std::string>(std::string_view)> judge;
};

/// "Keysight Technologies,33622A,MY53000001,A.02.03" split at the commas.
struct instrument_identity {
    std::string manufacturer;
    std::string model;
    std::string serial;
    std::string firmware;
    std::string raw; ///< the *IDN? response as received
};

/// The limits of an identified instrument of family `f` (its dialect's model
/// table in the registry); a model not in the table gets the family's lowest
/// maximum frequency and coarsest phase step, with `model` saying so.
model_limits limits_for(const instrument_identity& id, generator_family f);

/// Parses an *IDN? response (also the Siglent "*IDN SDG,..." form); throws
/// instrument_error when it has fewer than two fields.
instrument_identity parse_idn(std::string_view response);

/// A number read back from the instrument and how finely it was printed:
/// `resolution` is half a unit in the last printed digit (the true value
/// lies within value +- resolution).
struct readback_value {
    double value = 0.0;
    double resolution = 0.0;
};

/// Mantissa digits and exponent magnitude a read-back may have: instruments
/// print at most 17 digits and exponents up to 37 (9.9E+37, the SCPI infinity).
inline constexpr int max_scpi_digits = 24;
inline constexpr int max_scpi_exponent = 99;

/// Parses an IEEE 488.2 decimal number as instruments print it:
/// "+3.000066666666667E+07", "3.000067E+07", "30000666.666667HZ" (a unit
/// suffix HZ, V, VPP, VRMS, S, DEG or OHM is ignored, in any case). Throws
/// instrument_error on anything else: hex, INF/NAN, other suffixes, more
/// than max_scpi_digits digits, an exponent beyond max_scpi_exponent, or a
/// zero printed with a positive exponent ("0E5", which would claim a
/// resolution of 50000).
readback_value parse_scpi_number(std::string_view text);

/// Fixed-point with at most `decimals` digits after the point, trailing
/// zeros removed: 30000666.666667, 1, 0.5, 90.
std::string format_scpi_number(double v, int decimals = 6);

/// Generator phase [deg, in [0, 360)] for model phase psi [rad] (see above),
/// for an instrument whose programmed phase advances the sine (sign +1), or
/// delays it (sign -1: it is programmed at -(psi + 90 deg)).
double generator_phase_deg(double psi_rad, int sign = +1);
/// The inverse: model phase [rad, in (-pi, pi]] of a generator phase [deg].
double model_phase_rad(double generator_deg);

class scpi_dialect {
  public:
    virtual ~scpi_dialect() = default;
    virtual generator_family family() const = 0;
    virtual std::string name() const = 0;
    /// Sign of the programmed phase: +1 when a phase p starts the sine at
    /// sin(2 pi f t + p) after the sync (p advances the waveform), -1 when it
    /// delays it. Every supported guide describes the phase as the start
    /// phase, so all three are +1; drivers/README.md gives the one-minute
    /// scope check.
    virtual int phase_sign() const { return +1; }
    /// The known state everything starts from: reset and clear status.
    virtual std::vector<std::string> reset() const { return {"*RST", "*CLS"}; }
    /// Sent once after the reset: burst, sweep, modulation, coupling and
    /// tracking off, amplitude unit, output load and reference clock.
    virtual std::vector<std::string> setup(const instrument_setup& s) const = 0;
    /// Alternative commands, tried in order, that select the phase-locked
    /// (common timebase) mode where an instrument has one; with the query
    /// telling whether it took. Empty where the channels always share it.
    virtual std::vector<std::string> phase_lock_commands() const { return {}; }
    virtual std::optional<std::string> phase_lock_query() const { return std::nullopt; }
    virtual bool phase_locked(std::string_view) const { return true; }
    /// Read-back of the setup (coupling, tracking, reference, burst...).
    virtual std::vector<state_check> setup_checks(const instrument_setup& s) const = 0;
    /// Read-back of one programmed channel: waveform, amplitude, offset,
    /// load and output state (frequency and phase are checked separately).
    virtual std::vector<state_check> channel_checks(int channel, const sine_setting& sine,
                                                    output_load load) const = 0;
    /// Sine at the setting on `channel` (1-based).
    virtual std::vector<std::string> configure(int channel, const sine_setting& s) const = 0;
    virtual std::vector<std::string> output_on(int channel) const = 0;
    /// Restarts every channel's phase accumulator at its programmed phase.
    virtual std::vector<std::string> phase_sync() const = 0;
    virtual std::string frequency_query(int channel) const = 0;
    virtual readback_value parse_frequency(std::string_view response) const = 0;
    virtual std::string phase_query(int channel) const = 0;
    /// The generator phase in degrees.
    virtual readback_value parse_phase_deg(std::string_view response) const = 0;
    /// The error-queue query, or none where the instrument has no queue.
    virtual std::optional<std::string> error_query() const = 0;
    /// An error-queue entry: empty for "no error", else the entry's text.
    virtual std::optional<std::string> parse_error(std::string_view response) const;
};

/// Differences of a Siglent `Cn:BSWV?` answer from the programmed sine
/// (waveform, amplitude, offset); empty when everything matches.
std::vector<std::string> siglent_bswv_mismatches(std::string_view response, const sine_setting& s);

/// Keysight/Agilent 33500B and 33600A Trueform generators.
std::unique_ptr<scpi_dialect> make_keysight_dialect();
/// Rigol DG1000Z (DG1022Z, DG1032Z, DG1062Z).
std::unique_ptr<scpi_dialect> make_rigol_dialect();
/// Siglent SDG X series (SDG1000X, SDG2000X, SDG6000X).
std::unique_ptr<scpi_dialect> make_siglent_dialect();
/// The dialect of family `f` (the registry's); throws driver_error for a
/// family the registry does not hold.
std::unique_ptr<scpi_dialect> make_dialect(generator_family f);

/// The dialect for an identified instrument (the registry's first whose
/// manufacturer and model match, dialect_registry.hpp); throws
/// instrument_error naming the instrument and the supported families when
/// none fits.
std::unique_ptr<scpi_dialect> dialect_for(const instrument_identity& id);

} // namespace dtof::drivers
