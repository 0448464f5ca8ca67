#include "dtof/drivers/signal_generator.hpp"

#include <algorithm>
#include <cmath>

#include <dtof/core/error.hpp>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

namespace {

/// |x| wrapped into [0, 180] degrees.
double angle_distance_deg(double a, double b) {
    double d = std::fmod(std::fabs(a - b), 360.0);
    return d > 180.0 ? 360.0 - d : d;
}

std::string num(double v, int decimals = 6) {
    return format_scpi_number(v, decimals);
}

/// The coarsest read-back accepted as a check: a frequency to 10 ppm (every
/// supported model prints 7 or more significant digits), a phase to half a
/// degree (Siglent prints whole degrees).
constexpr double max_frequency_resolution = 1e-5;
constexpr double max_phase_resolution_deg = 0.5;

} // namespace

signal_generator::signal_generator(scpi_port& port, generator_options options)
    : port_(&port), opt_(options) {
    id_ = parse_idn(port_->query("*IDN?"));
    dialect_ = dialect_for(id_);
    init_limits();
    setup();
}

signal_generator::signal_generator(scpi_port& port, std::unique_ptr<scpi_dialect> dialect,
                                   generator_options options)
    : port_(&port), dialect_(std::move(dialect)), opt_(options) {
    id_ = parse_idn(port_->query("*IDN?"));
    init_limits();
    setup();
}

void signal_generator::init_limits() {
    limits_ = limits_for(id_, dialect_->family());
    if (opt_.max_sine_hz > 0) {
        limits_.max_sine_hz = opt_.max_sine_hz;
        limits_.model += " (limit set by generator_options)";
    }
}

std::string signal_generator::describe() const {
    return id_.manufacturer + " " + id_.model + " on " + port_->describe() + " (reference " +
           (opt_.reference == reference_clock::internal ? "internal" : "external 10 MHz") +
           ", load " + (opt_.load == output_load::high_z ? "high-Z" : "50 ohm") + ")";
}

void signal_generator::setup() {
    if (opt_.channels < 1) throw driver_error("generator_options::channels must be at least 1");
    const instrument_setup st{opt_.channels, opt_.load, opt_.reference, opt_.reference_output};
    if (opt_.reset)
        for (const auto& c : dialect_->reset())
            send(c);
    for (const auto& c : dialect_->setup(st))
        send(c);
    // The phase-locked mode, in the first spelling the firmware takes.
    if (const auto q = dialect_->phase_lock_query()) {
        bool locked = false;
        std::string last;
        for (const auto& c : dialect_->phase_lock_commands()) {
            send(c);
            last = ask(*q);
            if ((locked = dialect_->phase_locked(last))) break;
        }
        if (!locked)
            throw readback_mismatch(describe() + ": the phase-locked mode was not accepted ('" +
                                    *q + "' answers '" + last + "')");
    }
    barrier("setup");
    check_errors("setup");
    run_checks(dialect_->setup_checks(st), "setup");
}

void signal_generator::barrier(const std::string& context) {
    const std::string r = ask("*OPC?");
    std::string t = r;
    while (!t.empty() && (t.back() == ' ' || t.back() == '\r' || t.back() == '\n'))
        t.pop_back();
    if (t != "1" && t != "+1")
        throw instrument_error(describe() + ": *OPC? after " + context + " answered '" + r +
                               "', expected 1");
}

void signal_generator::run_checks(const std::vector<state_check>& checks,
                                  const std::string& context) {
    std::vector<std::string> bad;
    for (const auto& c : checks)
        if (auto m = c.judge(ask(c.query))) bad.push_back(c.query + ": " + *m);
    if (bad.empty()) return;
    std::string msg = describe() + ", " + context + ":";
    for (const auto& b : bad)
        msg += "\n    " + b;
    throw readback_mismatch(msg);
}

void signal_generator::send(const std::string& command) {
    port_->write(command);
}

std::string signal_generator::ask(const std::string& query) {
    return port_->query(query);
}

void signal_generator::check_errors(const std::string& context) {
    const auto q = dialect_->error_query();
    if (!q) return;
    std::vector<std::string> errors;
    for (int i = 0; i < opt_.max_error_entries; ++i) {
        auto e = dialect_->parse_error(ask(*q));
        if (!e) break;
        errors.push_back(*e);
        if (i + 1 == opt_.max_error_entries)
            errors.push_back("(the queue was still not empty after " +
                             std::to_string(opt_.max_error_entries) + " reads)");
    }
    if (errors.empty()) return;
    std::string msg = describe() + " reported an error after " + context + ":";
    for (const auto& e : errors)
        msg += "\n    " + e;
    throw instrument_error(msg);
}

channel_readback signal_generator::read_back(int channel) {
    channel_readback r;
    r.frequency_hz = dialect_->parse_frequency(ask(dialect_->frequency_query(channel)));
    r.phase_deg = dialect_->parse_phase_deg(ask(dialect_->phase_query(channel)));
    return r;
}

void signal_generator::program(std::span<const channel_program> channels, double exposure_s) {
    if (!(exposure_s > 0) || !std::isfinite(exposure_s))
        throw dtof::plan_error("generator program: the exposure must be a positive number of "
                               "seconds, got " +
                               num(exposure_s, 9));
    for (const auto& p : channels) {
        if (p.channel < 1 || p.channel > opt_.channels)
            throw driver_error(describe() + ": channel " + std::to_string(p.channel) +
                               " does not exist (it has " + std::to_string(opt_.channels) + ")");
        if (p.sine.frequency_hz > limits_.max_sine_hz)
            throw dtof::plan_error("channel " + std::to_string(p.channel) + ": " +
                                   num(p.sine.frequency_hz) + " Hz is above the " +
                                   num(limits_.max_sine_hz / 1e6) + " MHz sine limit of the " +
                                   limits_.model + " (" + describe() +
                                   "); lower the frequency plan or use a faster model");
        const double periods = p.sine.frequency_hz * exposure_s;
        const double n = std::round(periods);
        if (!(n >= 1) ||
            (p.whole_periods && std::fabs(periods - n) > opt_.orthogonality_tolerance * n))
            throw dtof::plan_error(
                "channel " + std::to_string(p.channel) + ": " + num(p.sine.frequency_hz) +
                " Hz times the exposure " + num(exposure_s, 12) + " s is " + num(periods, 9) +
                " periods, not an integer to " + num(opt_.orthogonality_tolerance * 1e9, 3) +
                " ppb; set f = n / T");
    }
    std::string what;
    for (const auto& p : channels) {
        for (const auto& c : dialect_->configure(p.channel, p.sine))
            send(c);
        if (std::find(enabled_.begin(), enabled_.end(), p.channel) == enabled_.end()) {
            for (const auto& c : dialect_->output_on(p.channel))
                send(c);
            enabled_.push_back(p.channel);
        }
        what += (what.empty() ? "" : ", ") + std::string("channel ") + std::to_string(p.channel) +
                " at " + num(p.sine.frequency_hz) + " Hz";
    }
    check_errors("configuring " + what);
    for (const auto& p : channels)
        verify(p, exposure_s);
}

void signal_generator::verify(const channel_program& p, double exposure_s) {
    const auto r = read_back(p.channel);
    // Whole periods: against the integer the plan needs; else against the setting.
    const double n = p.whole_periods ? std::round(p.sine.frequency_hz * exposure_s)
                                     : p.sine.frequency_hz * exposure_s;
    const double err_periods = std::fabs(r.frequency_hz.value * exposure_s - n);
    const double allowed =
        std::max(opt_.orthogonality_tolerance * n, r.frequency_hz.resolution * exposure_s);
    std::vector<std::string> bad;
    // A read-back printed so coarsely that its resolution would hide any error
    // ("3E+07" = 30 MHz +- 5 MHz) cannot confirm the setting.
    if (!(r.frequency_hz.resolution <= max_frequency_resolution * p.sine.frequency_hz))
        bad.push_back("frequency reads back as " + num(r.frequency_hz.value) + " Hz +- " +
                      num(r.frequency_hz.resolution) +
                      " Hz: printed too coarsely to check the setting");
    else if (!(err_periods <= allowed))
        bad.push_back("frequency reads back as " + num(r.frequency_hz.value) + " Hz, set " +
                      num(p.sine.frequency_hz) +
                      " Hz: " + num(r.frequency_hz.value * exposure_s, 9) +
                      " periods per exposure instead of " + num(n, p.whole_periods ? 0 : 9) +
                      " (tolerance " + num(allowed, 9) + " periods)");
    const double want_deg = generator_phase_deg(p.sine.phase_rad, dialect_->phase_sign());
    const double dphi = angle_distance_deg(r.phase_deg.value, want_deg);
    // The instrument keeps the phase to its resolution: half a step is exact.
    const double phi_allowed = std::max({opt_.phase_tolerance_deg, r.phase_deg.resolution,
                                         0.5 * limits_.phase_resolution_deg * (1 + 1e-9)});
    if (!(r.phase_deg.resolution <= max_phase_resolution_deg))
        bad.push_back("phase reads back as " + num(r.phase_deg.value) + " deg +- " +
                      num(r.phase_deg.resolution) +
                      " deg: printed too coarsely to check the setting");
    else if (!(dphi <= phi_allowed))
        bad.push_back("phase reads back as " + num(r.phase_deg.value) + " deg, set " +
                      num(want_deg) + " deg");
    for (const auto& c : dialect_->channel_checks(p.channel, p.sine, opt_.load))
        if (auto m = c.judge(ask(c.query))) bad.push_back(c.query + ": " + *m);
    if (bad.empty()) return;
    std::string msg = describe() + ", channel " + std::to_string(p.channel) + ":";
    for (const auto& b : bad)
        msg += "\n    " + b;
    throw readback_mismatch(msg);
}

void signal_generator::sync_phase() {
    for (const auto& c : dialect_->phase_sync())
        send(c);
    barrier("the phase sync");
    check_errors("the phase sync");
}

} // namespace dtof::drivers
