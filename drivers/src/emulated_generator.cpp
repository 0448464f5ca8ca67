#include "dtof/drivers/emulated_generator.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include <dtof/core/constants.hpp>

#include "dtof/drivers/errors.hpp"
#include "dtof/drivers/usbtmc_header.hpp"

namespace dtof::drivers {

namespace {

// libusb codes the emulator reports with, without depending on libusb.
constexpr int libusb_error_pipe = -9;
constexpr int libusb_error_overflow = -8;

std::string upper(std::string_view s) {
    std::string u(s);
    for (auto& c : u)
        c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return u;
}

std::string trim(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())))
        s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())))
        s.remove_suffix(1);
    return std::string(s);
}

/// SCPI keyword match: the short form (the upper-case letters of `spec`) or
/// the long form, case-insensitive ("SOUR" or "SOURCE" for "SOURce").
bool kw(std::string_view token, std::string_view spec) {
    std::string short_form, long_form;
    for (char c : spec) {
        if (std::isupper(static_cast<unsigned char>(c))) short_form += c;
        long_form += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
    const std::string u = upper(token);
    return u == short_form || u == long_form;
}

/// "SOUR2" -> ("SOUR2" without digits, 2); no digits -> suffix 0.
std::pair<std::string, int> split_suffix(const std::string& token) {
    std::size_t i = token.size();
    while (i > 0 && std::isdigit(static_cast<unsigned char>(token[i - 1])))
        --i;
    if (i == token.size()) return {token, 0};
    return {token.substr(0, i), std::atoi(token.c_str() + i)};
}

bool parse_double(const std::string& s, double& out) {
    const std::string t = trim(s);
    if (t.empty()) return false;
    char* end = nullptr;
    out = std::strtod(t.c_str(), &end);
    return end != t.c_str() && *end == '\0' && std::isfinite(out);
}

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= s.size(); ++i)
        if (i == s.size() || s[i] == sep) {
            out.push_back(trim(std::string_view(s).substr(start, i - start)));
            start = i + 1;
        }
    return out;
}

std::string sci(double v, int decimals) {
    char b[64];
    std::snprintf(b, sizeof b, "%+.*E", decimals, v);
    return b;
}

bool on_off(const std::string& a, bool& out) {
    const std::string u = upper(trim(a));
    if (u == "ON" || u == "1") return out = true, true;
    if (u == "OFF" || u == "0") return out = false, true;
    return false;
}

double wrap360(double d) {
    d = std::fmod(d, 360.0);
    return d < 0 ? d + 360.0 : d;
}

} // namespace

emulated_generator::emulated_generator(generator_family family, int channels,
                                       emulator_faults faults, emulator_behaviour behaviour)
    : family_(family), faults_(std::move(faults)), behaviour_(std::move(behaviour)),
      channels_(static_cast<std::size_t>(std::max(1, channels))) {
    if (family_ != generator_family::keysight_trueform &&
        family_ != generator_family::rigol_dg1000z && family_ != generator_family::siglent_sdg)
        throw driver_error("emulated generator: no emulation of the '" +
                           std::string(family_.name()) +
                           "' dialect (keysight, rigol and siglent are emulated)");
    if (behaviour_.max_packet_size == 0) behaviour_.max_packet_size = 64;
    reset_state();
    if (behaviour_.leftover_state) {
        for (auto& c : channels_) {
            c.burst = c.sweep = c.modulation = true;
            c.load_ohm = 50.0;
        }
        coupling_ = tracking_ = true;
        angle_unit_ = "RAD";
        phase_locked_ = false;
    }
}

void emulated_generator::reset_state() {
    // What *RST restores (each manual's "factory default" table): 1 kHz sine,
    // outputs off, no burst, sweep or modulation, no coupling or tracking,
    // degrees; Keysight resets the load to 50 ohm, Rigol and Siglent to high
    // impedance; the Siglent channels become independent. *RST leaves the
    // error queue and the reference clock source alone (IEEE 488.2 10.32; the
    // reference is a system setting).
    channel_state d;
    if (family_ == generator_family::keysight_trueform) d.load_ohm = 50.0;
    if (family_ == generator_family::rigol_dg1000z) d.amplitude_vpp = 5.0;
    if (family_ == generator_family::siglent_sdg) d.amplitude_vpp = 4.0;
    channels_.assign(channels_.size(), d);
    coupling_ = tracking_ = false;
    phase_locked_ = false;
    angle_unit_ = "DEG";
}

double emulated_generator::max_sine_hz() const {
    // The instrument's own limit (its datasheet), kept here apart from the
    // driver's table so the driver's plan check is tested against it.
    const std::string m = idn().substr(idn().find(',') + 1);
    const std::string model = m.substr(0, m.find(','));
    static const std::map<std::string, double> limit = {
        {"33509B", 20e6},   {"33510B", 20e6},   {"33511B", 20e6},   {"33512B", 20e6},
        {"33519B", 30e6},   {"33520B", 30e6},   {"33521B", 30e6},   {"33522B", 30e6},
        {"33611A", 80e6},   {"33612A", 80e6},   {"33621A", 120e6},  {"33622A", 120e6},
        {"DG1022Z", 25e6},  {"DG1032Z", 30e6},  {"DG1062Z", 60e6},  {"SDG1032X", 30e6},
        {"SDG1062X", 60e6}, {"SDG2042X", 40e6}, {"SDG2082X", 80e6}, {"SDG2122X", 120e6}};
    const auto it = limit.find(model);
    return it == limit.end() ? 20e6 : it->second;
}

double emulated_generator::phase_step_deg() const {
    return family_ == generator_family::keysight_trueform ? 0.001 : 0.1;
}

double emulated_generator::load_value(const std::string& arg, bool& ok) const {
    const std::string u = upper(trim(arg));
    ok = true;
    if (u == "INF" || u == "INFINITY" || u == "HZ" || u == "MAX" || u == "MAXIMUM") return 0.0;
    double v = 0;
    if (parse_double(u, v) && v >= 1 && v <= 10000) return v;
    if (parse_double(u, v) && v >= 9.9e37) return 0.0;
    ok = false;
    return 0.0;
}

emulated_generator::~emulated_generator() = default;

std::string emulated_generator::idn() const {
    const std::string& m = behaviour_.model;
    if (family_ == generator_family::keysight_trueform)
        return "Keysight Technologies," + (m.empty() ? "33622A" : m) +
               ",MY53000001,A.02.03-3.15-2.00-58-00";
    if (family_ == generator_family::rigol_dg1000z)
        return "Rigol Technologies," + (m.empty() ? "DG1062Z" : m) + ",DG1ZA000000001,00.01.14";
    if (family_ == generator_family::siglent_sdg)
        return "Siglent Technologies," + (m.empty() ? "SDG2122X" : m) +
               ",SDG2XCAD000001,2.01.01.35R3";
    return "dtof,emulated,0,0";
}

std::string emulated_generator::describe() const {
    const std::string id = idn();
    const auto a = id.find(','), b = id.find(',', a + 1);
    return "emulated " + id.substr(0, a) + " " + id.substr(a + 1, b - a - 1);
}

const emulated_generator::channel_state& emulated_generator::channel(int n) const {
    if (n < 1 || n > channels())
        throw driver_error("emulated generator: no channel " + std::to_string(n));
    return channels_[static_cast<std::size_t>(n - 1)];
}

void emulated_generator::count_transfer() {
    ++transfers_;
    if (faults_.lost_at > 0 && transfers_ >= faults_.lost_at) lost_ = true;
    if (lost_)
        throw device_lost(describe() + ": the device is gone (unplugged or powered off); "
                                       "reconnect it and start again.");
}

void emulated_generator::bulk_out(std::span<const std::uint8_t> bytes, milliseconds timeout) {
    count_transfer();
    ++bulk_out_count_;
    const auto h = usbtmc::decode_bulk_out_header(bytes);
    if (faults_.bulk_out_timeout_at == bulk_out_count_) {
        // Half the transfer reached the device; it waits for the rest.
        out_stalled_tag_ = h.btag;
        input_.append(reinterpret_cast<const char*>(bytes.data()) + usbtmc::header_size,
                      std::min<std::size_t>(h.transfer_size, bytes.size() - usbtmc::header_size) /
                          2);
        throw timeout_error(describe() + ": bulk OUT not accepted within " +
                            std::to_string(timeout.count()) + " ms (injected)");
    }
    if (out_stalled_tag_)
        throw endpoint_stalled(libusb_error_pipe, describe() +
                                                      ": the bulk OUT endpoint is halted after an "
                                                      "unfinished transfer; abort it first");
    if (bytes.size() % 4 != 0)
        throw endpoint_stalled(libusb_error_pipe,
                               describe() + ": Bulk-OUT transfer of " +
                                   std::to_string(bytes.size()) +
                                   " bytes is not a multiple of 4; the device stalls the endpoint");
    if (h.msg_id == usbtmc::dev_dep_msg_out) {
        if (bytes.size() < usbtmc::header_size + h.transfer_size || h.transfer_size == 0)
            throw endpoint_stalled(libusb_error_pipe,
                                   describe() + ": DEV_DEP_MSG_OUT TransferSize " +
                                       std::to_string(h.transfer_size) + " does not fit the " +
                                       std::to_string(bytes.size()) + "-byte transfer");
        input_.append(reinterpret_cast<const char*>(bytes.data()) + usbtmc::header_size,
                      h.transfer_size);
        if (h.attributes & 0x01) {
            std::string message;
            message.swap(input_);
            execute(message);
        }
    } else if (h.msg_id == usbtmc::request_dev_dep_msg_in) {
        request_ = pending_request{h.btag, h.transfer_size};
    } else {
        throw endpoint_stalled(libusb_error_pipe, describe() + ": MsgID " +
                                                      std::to_string(h.msg_id) +
                                                      " is not supported");
    }
}

std::vector<std::uint8_t> emulated_generator::bulk_in(std::size_t max_bytes, milliseconds timeout) {
    count_transfer();
    ++bulk_in_count_;
    const std::string waited = " within " + std::to_string(timeout.count()) + " ms";
    if (faults_.timeout_at == bulk_in_count_)
        throw timeout_error(describe() + ": no answer" + waited + " (injected)");
    if (in_fifo_.empty()) {
        if (!request_)
            throw timeout_error(describe() + ": no answer" + waited +
                                ": no REQUEST_DEV_DEP_MSG_IN was pending");
        if (output_.empty())
            throw timeout_error(describe() + ": no answer" + waited +
                                ": the last message was not a query, so there is nothing to read");
        ++responses_;
        const std::size_t n = std::min<std::size_t>(request_->max_size, output_.size());
        const std::string payload = output_.substr(0, n);
        output_.erase(0, n);
        auto frame = usbtmc::encode_dev_dep_msg_in(
            request_->btag,
            std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(payload.data()),
                                          payload.size()),
            output_.empty());
        in_tag_ = request_->btag;
        request_.reset();
        if (faults_.wrong_btag_at == responses_) {
            frame[1] = static_cast<std::uint8_t>(in_tag_ == 255 ? 1 : in_tag_ + 1);
            frame[2] = static_cast<std::uint8_t>(~frame[1]);
        }
        if (faults_.short_read_at == responses_)
            frame.resize(usbtmc::header_size + payload.size() / 2);
        const std::size_t mps = behaviour_.max_packet_size;
        bool zlp = frame.size() % mps == 0;
        if (zlp && behaviour_.pad_instead_of_zlp) {
            frame.resize(frame.size() + 4, 0); // alignment bytes instead of a zero-length packet
            zlp = false;
        }
        if (behaviour_.split_at_packet) {
            for (std::size_t i = 0; i < frame.size(); i += mps)
                in_fifo_.emplace_back(
                    frame.begin() + static_cast<std::ptrdiff_t>(i),
                    frame.begin() + static_cast<std::ptrdiff_t>(std::min(i + mps, frame.size())));
            if (zlp) in_fifo_.emplace_back(); // the zero-length packet ends the transfer
        } else {
            in_fifo_.push_back(std::move(frame)); // the zero-length packet ends it in the same read
        }
    }
    auto chunk = std::move(in_fifo_.front());
    in_fifo_.pop_front();
    if (chunk.size() > max_bytes)
        throw usb_error(libusb_error_overflow,
                        describe() + ": the response of " + std::to_string(chunk.size()) +
                            " bytes overflows the " + std::to_string(max_bytes) + "-byte buffer");
    return chunk;
}

std::size_t emulated_generator::control_in(const control_setup& s, std::span<std::uint8_t> d,
                                           milliseconds) {
    if (lost_)
        throw device_lost(describe() + ": the device is gone; reconnect it and start again.");
    std::fill(d.begin(), d.end(), std::uint8_t{0});
    const auto put = [&](std::size_t i, std::uint8_t v) {
        if (i < d.size()) d[i] = v;
    };
    switch (s.request) {
    case usbtmc::initiate_clear:
        input_.clear();
        output_.clear();
        in_fifo_.clear();
        request_.reset();
        out_stalled_tag_.reset();
        ++clears_;
        put(0, usbtmc::status_success);
        return std::min<std::size_t>(d.size(), 1);
    case usbtmc::check_clear_status:
        put(0, faults_.clear_stays_pending ? usbtmc::status_pending : usbtmc::status_success);
        return std::min<std::size_t>(d.size(), 2);
    case usbtmc::initiate_abort_bulk_in:
        ++aborts_;
        // USBTMC 1.0 Table 18: SUCCESS for the transfer in progress with this
        // bTag; TRANSFER_NOT_IN_PROGRESS when another is, or none is but the
        // FIFO holds data; FAILED when nothing is in progress and it is empty.
        if ((request_ && request_->btag == s.value) || (!in_fifo_.empty() && in_tag_ == s.value)) {
            request_.reset();
            output_.clear();
            in_fifo_.clear();
            put(0, usbtmc::status_success);
            put(1, static_cast<std::uint8_t>(s.value));
        } else if (!in_fifo_.empty() || request_) {
            put(0, usbtmc::status_transfer_not_in_progress);
            put(1, in_tag_);
        } else {
            put(0, usbtmc::status_failed);
        }
        return std::min<std::size_t>(d.size(), 2);
    case usbtmc::check_abort_bulk_in_status:
        put(0, usbtmc::status_success);
        put(1, in_fifo_.empty() ? 0 : 1);
        return std::min<std::size_t>(d.size(), 8);
    case usbtmc::initiate_abort_bulk_out:
        ++aborts_out_;
        if (out_stalled_tag_ && *out_stalled_tag_ == s.value) {
            input_.clear(); // the half-received message is dropped
            out_stalled_tag_.reset();
            put(0, usbtmc::status_success);
            put(1, static_cast<std::uint8_t>(s.value));
        } else {
            put(0, usbtmc::status_transfer_not_in_progress);
        }
        return std::min<std::size_t>(d.size(), 2);
    case usbtmc::check_abort_bulk_out_status:
        put(0, usbtmc::status_success);
        return std::min<std::size_t>(d.size(), 8);
    case usbtmc::get_capabilities:
        put(0, usbtmc::status_success);
        put(2, 0x00); // bcdUSBTMC 1.00
        put(3, 0x01);
        put(12, 0x00); // bcdUSB488 1.00
        put(13, 0x01);
        return std::min<std::size_t>(d.size(), 24);
    default:
        throw endpoint_stalled(libusb_error_pipe, describe() + ": class request " +
                                                      std::to_string(s.request) + " not supported");
    }
}

void emulated_generator::clear_halt(bool) {
    if (lost_)
        throw device_lost(describe() + ": the device is gone; reconnect it and start again.");
}

void emulated_generator::push_error(int code, const std::string& text) {
    char b[16];
    std::snprintf(b, sizeof b, family_ == generator_family::keysight_trueform ? "%+d" : "%d", code);
    errors_.push_back(std::string(b) + ",\"" + text + "\"");
    if (errors_.size() > 20) { // the queue overflows like a real one: last entry replaced
        errors_.resize(20);
        errors_.back() = "-350,\"Queue overflow\"";
    }
}

double emulated_generator::read_frequency(int n) const {
    double f = channel(n).frequency_hz;
    if (faults_.frequency_offset_channel == 0 || faults_.frequency_offset_channel == n)
        f += faults_.frequency_offset_hz;
    return f;
}

emulated_generator::channel_state* emulated_generator::channel_for(const std::string& token,
                                                                   const char* keyword) {
    const auto [base, n] = split_suffix(token);
    if (!kw(base, keyword)) return nullptr;
    const int c = n == 0 ? 1 : n;
    if (c < 1 || c > channels()) {
        push_error(-114, "Header suffix out of range");
        return nullptr;
    }
    return &channels_[static_cast<std::size_t>(c - 1)];
}

std::optional<emulated_generator::source_prefix>
emulated_generator::strip_source(const std::vector<std::string>& h) {
    source_prefix p{&channels_[0], 1, h};
    if (!h.empty() && kw(split_suffix(h[0]).first, "SOURce")) {
        p.channel = channel_for(h[0], "SOURce");
        if (!p.channel) return std::nullopt;
        p.number = std::max(1, split_suffix(h[0]).second);
        p.rest.erase(p.rest.begin());
    }
    return p;
}

void emulated_generator::execute(const std::string& message) {
    // Program message units are separated by ';' (outside quoted strings).
    std::string unit;
    bool quoted = false;
    for (char c : message) {
        if (c == '"') quoted = !quoted;
        if (c == ';' && !quoted) {
            execute_one(unit);
            unit.clear();
        } else {
            unit += c;
        }
    }
    execute_one(unit);
}

void emulated_generator::execute_one(std::string command) {
    command = trim(command);
    if (command.empty()) return;
    log_.push_back(command);
    std::string header = command, args;
    if (const auto sp = command.find_first_of(" \t"); sp != std::string::npos) {
        header = command.substr(0, sp);
        args = trim(std::string_view(command).substr(sp + 1));
    }
    if (!header.empty() && header.front() == ':') header.erase(0, 1);
    const bool query = !header.empty() && header.back() == '?';
    if (query) header.pop_back();
    if (!query && !faults_.reject_header.empty() && upper(header) == upper(faults_.reject_header)) {
        push_error(-222, "Data out of range");
        return;
    }
    std::optional<std::string> answer;
    const std::string u = upper(header);
    if (!u.empty() && u.front() == '*') {
        if (u == "*IDN" && query)
            answer = idn();
        else if (u == "*OPC" && query)
            answer = "1";
        else if (u == "*RST" && !query)
            reset_state();
        else if (u == "*CLS" && !query)
            errors_.clear();
        else if ((u == "*OPC" || u == "*WAI") && !query) {
        } else
            push_error(-113, "Undefined header");
    } else {
        const auto h = split(header, ':');
        if (family_ == generator_family::keysight_trueform)
            answer = keysight(h, args, query);
        else if (family_ == generator_family::rigol_dg1000z)
            answer = rigol(h, args, query);
        else
            answer = siglent(h, args, query);
    }
    if (answer) output_ += *answer + "\n";
}

std::optional<std::string> emulated_generator::keysight(const std::vector<std::string>& h,
                                                        const std::string& args, bool query) {
    const auto undefined = [&]() -> std::optional<std::string> {
        push_error(-113, "Undefined header");
        return std::nullopt;
    };
    const auto number = [&](double& v) {
        if (parse_double(args, v)) return true;
        push_error(-224, "Illegal parameter value");
        return false;
    };
    if (h.size() == 2 && kw(h[0], "SYSTem") && kw(h[1], "ERRor") && query) {
        if (errors_.empty()) return std::string("+0,\"No error\"");
        auto e = errors_.front();
        errors_.pop_front();
        return e;
    }
    if (h.size() == 2 && kw(h[0], "UNIT") && kw(h[1], "ANGLe")) {
        if (query) return angle_unit_;
        const std::string a = upper(args);
        if (kw(a, "DEGree"))
            angle_unit_ = "DEG";
        else if (kw(a, "RADian"))
            angle_unit_ = "RAD";
        else
            push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (!h.empty() && split_suffix(h[0]).first.size() && kw(split_suffix(h[0]).first, "OUTPut")) {
        auto* c = channel_for(h[0], "OUTPut");
        if (c && h.size() == 2 && kw(h[1], "LOAD")) {
            if (query)
                return c->load_ohm == 0 ? std::string("+9.90000000000000E+37")
                                        : sci(c->load_ohm, 14);
            bool ok = false;
            const double v = load_value(args, ok);
            if (ok)
                c->load_ohm = v;
            else
                push_error(-224, "Illegal parameter value");
            return std::nullopt;
        }
        if (!c || h.size() != 1) return c ? undefined() : std::nullopt;
        if (query) return std::string(c->output ? "1" : "0");
        if (!on_off(args, c->output)) push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (!h.empty() && kw(h[0], "ROSCillator") && h.size() >= 2 && kw(h[1], "SOURce")) {
        if (h.size() == 3 && kw(h[2], "AUTO")) {
            if (query) return std::string("0");
            bool on = false;
            if (!on_off(args, on)) push_error(-224, "Illegal parameter value");
            return std::nullopt;
        }
        if (h.size() != 2) return undefined();
        if (query) return std::string(external_ref_ ? "EXT" : "INT");
        const std::string a = upper(args);
        if (kw(a, "INTernal"))
            external_ref_ = false;
        else if (kw(a, "EXTernal"))
            external_ref_ = true;
        else
            push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    // [SOURce<n>:]...
    const auto source = strip_source(h);
    if (!source) return std::nullopt;
    channel_state* const c = source->channel;
    const int n = source->number;
    const std::vector<std::string>& rest = source->rest;
    if (rest.size() == 1 && kw(rest[0], "FUNCtion")) {
        if (query) return c->function;
        if (kw(upper(args), "SINusoid"))
            c->function = "SIN";
        else
            c->function = upper(args);
        return std::nullopt;
    }
    if (rest.size() == 1 && kw(rest[0], "FREQuency")) {
        if (query) return sci(read_frequency(n), 14);
        double v = 0;
        if (!number(v)) return std::nullopt;
        if (v < 1e-6 || v > max_sine_hz()) {
            push_error(-222, "Data out of range;value clipped to upper limit");
            v = std::clamp(v, 1e-6, max_sine_hz());
        }
        c->frequency_hz = v;
        return std::nullopt;
    }
    if (rest.size() >= 2 && kw(rest[0], "FREQuency") && kw(rest[1], "COUPle")) {
        if (query) return std::string(coupling_ ? "1" : "0");
        if (!on_off(args, coupling_)) push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (rest.size() >= 2 && kw(rest[0], "VOLTage") && kw(rest[1], "COUPle")) {
        bool on = false;
        if (query) return std::string(coupling_ ? "1" : "0");
        if (!on_off(args, on)) push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (rest.size() == 1 && kw(rest[0], "TRACk")) {
        if (query) return std::string(tracking_ ? "ON" : "OFF");
        const std::string a = upper(args);
        if (a == "OFF" || a == "0")
            tracking_ = false;
        else if (a == "ON" || a == "1" || kw(a, "INVerted"))
            tracking_ = true;
        else
            push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (rest.size() == 2 && kw(rest[1], "STATe") &&
        (kw(rest[0], "BURSt") || kw(rest[0], "SWEep") || kw(rest[0], "AM") || kw(rest[0], "FM") ||
         kw(rest[0], "PM") || kw(rest[0], "FSKey"))) {
        bool& flag = kw(rest[0], "BURSt")   ? c->burst
                     : kw(rest[0], "SWEep") ? c->sweep
                                            : c->modulation;
        if (query) return std::string(flag ? "1" : "0");
        if (!on_off(args, flag)) push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (rest.size() == 1 && kw(rest[0], "VOLTage")) {
        if (query) return sci(c->amplitude_vpp, 14);
        double v = 0;
        if (number(v)) c->amplitude_vpp = v;
        return std::nullopt;
    }
    if (rest.size() == 2 && kw(rest[0], "VOLTage") && kw(rest[1], "OFFSet")) {
        if (query) return sci(c->offset_v, 14);
        double v = 0;
        if (number(v)) c->offset_v = v;
        return std::nullopt;
    }
    if (rest.size() == 2 && kw(rest[0], "VOLTage") && kw(rest[1], "UNIT")) {
        if (query) return std::string("VPP");
        return std::nullopt;
    }
    if (rest.size() == 1 && kw(rest[0], "PHASe")) {
        const double scale = angle_unit_ == "RAD" ? 180.0 / pi : 1.0;
        if (query) return sci(c->phase_deg / scale, 14);
        double v = 0;
        if (!number(v)) return std::nullopt;
        if (std::fabs(v * scale) > 360.0) {
            push_error(-222, "Data out of range");
            return std::nullopt;
        }
        c->phase_deg = std::round(v * scale / phase_step_deg()) * phase_step_deg();
        return std::nullopt;
    }
    if (rest.size() == 2 && kw(rest[0], "PHASe") && kw(rest[1], "SYNChronize") && !query) {
        ++phase_syncs_;
        return std::nullopt;
    }
    return undefined();
}

std::optional<std::string> emulated_generator::rigol(const std::vector<std::string>& h,
                                                     const std::string& args, bool query) {
    const auto undefined = [&]() -> std::optional<std::string> {
        push_error(-113, "Undefined header");
        return std::nullopt;
    };
    const auto rsci = [](double v) {
        char b[32];
        std::snprintf(b, sizeof b, "%.6E", v);
        return std::string(b);
    };
    if (h.size() == 2 && kw(h[0], "SYSTem") && kw(h[1], "ERRor") && query) {
        if (errors_.empty()) return std::string("0,\"No error\"");
        auto e = errors_.front();
        errors_.pop_front();
        return e;
    }
    if (!h.empty() && kw(h[0], "COUPling") &&
        (h.size() == 1 || (h.size() == 2 && kw(h[1], "STATe")))) {
        if (query) return std::string(coupling_ ? "ON" : "OFF");
        if (!on_off(args, coupling_)) push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (h.size() == 3 && kw(h[0], "SYSTem") && kw(h[1], "ROSCillator") && kw(h[2], "SOURce")) {
        if (query) return std::string(external_ref_ ? "EXT" : "INT");
        const std::string a = upper(args);
        if (kw(a, "INTernal"))
            external_ref_ = false;
        else if (kw(a, "EXTernal"))
            external_ref_ = true;
        else
            push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (!h.empty() && kw(split_suffix(h[0]).first, "OUTPut") && h.size() == 2 && kw(h[1], "LOAD")) {
        auto* c = channel_for(h[0], "OUTPut");
        if (!c) return std::nullopt;
        if (query) return c->load_ohm == 0 ? std::string("INFINITY") : rsci(c->load_ohm);
        bool ok = false;
        const double v = load_value(args, ok);
        if (ok)
            c->load_ohm = v;
        else
            push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (!h.empty() && kw(split_suffix(h[0]).first, "OUTPut") &&
        (h.size() == 1 || (h.size() == 2 && kw(h[1], "STATe")))) {
        auto* c = channel_for(h[0], "OUTPut");
        if (!c) return std::nullopt;
        if (query) return std::string(c->output ? "ON" : "OFF");
        if (!on_off(args, c->output)) push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    // [SOURce<n>:]...
    const auto source = strip_source(h);
    if (!source) return std::nullopt;
    channel_state* const c = source->channel;
    const int n = source->number;
    const std::vector<std::string>& rest = source->rest;
    if (rest.size() == 2 && kw(rest[0], "APPLy") && kw(rest[1], "SINusoid") && !query) {
        const auto v = split(args, ',');
        double f = 1000, a = 5, o = 0, p = 0;
        if ((v.size() > 0 && !parse_double(v[0], f)) || (v.size() > 1 && !parse_double(v[1], a)) ||
            (v.size() > 2 && !parse_double(v[2], o)) || (v.size() > 3 && !parse_double(v[3], p)) ||
            v.size() > 4) {
            push_error(-224, "Illegal parameter value");
            return std::nullopt;
        }
        if (f < 1e-6 || f > max_sine_hz() || p < 0 || p > 360) {
            push_error(-222, "Data out of range");
            return std::nullopt;
        }
        c->function = "SIN";
        c->frequency_hz = f;
        c->amplitude_vpp = a;
        c->offset_v = o;
        c->phase_deg = std::round(p / phase_step_deg()) * phase_step_deg();
        return std::nullopt;
    }
    if (!rest.empty() && (kw(rest[0], "BURSt") || kw(rest[0], "MOD") || kw(rest[0], "SWEep")) &&
        (rest.size() == 1 || (rest.size() == 2 && kw(rest[1], "STATe")))) {
        if (kw(rest[0], "SWEep") && rest.size() == 1) return undefined();
        bool& flag = kw(rest[0], "BURSt") ? c->burst
                     : kw(rest[0], "MOD") ? c->modulation
                                          : c->sweep;
        if (query) return std::string(flag ? "ON" : "OFF");
        if (!on_off(args, flag)) push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (rest.size() == 1 && kw(rest[0], "FUNCtion") && query) return c->function;
    if (rest.size() == 1 && kw(rest[0], "VOLTage") && query) return rsci(c->amplitude_vpp);
    if (rest.size() == 2 && kw(rest[0], "VOLTage") && kw(rest[1], "OFFSet") && query)
        return rsci(c->offset_v);
    if (rest.size() == 2 && kw(rest[0], "VOLTage") && kw(rest[1], "UNIT")) {
        if (query) return std::string("VPP");
        if (upper(args) != "VPP" && upper(args) != "VRMS" && upper(args) != "DBM")
            push_error(-224, "Illegal parameter value");
        return std::nullopt;
    }
    if (!rest.empty() && kw(rest[0], "FREQuency") &&
        (rest.size() == 1 || (rest.size() == 2 && kw(rest[1], "FIXed")))) {
        if (query) return rsci(read_frequency(n));
        double v = 0;
        if (!parse_double(args, v) || v < 1e-6 || v > max_sine_hz()) {
            push_error(-222, "Data out of range");
            return std::nullopt;
        }
        c->frequency_hz = v;
        return std::nullopt;
    }
    if (!rest.empty() && kw(rest[0], "PHASe") &&
        (rest.size() == 1 || (rest.size() == 2 && kw(rest[1], "ADJust")))) {
        if (query) return rsci(c->phase_deg);
        double v = 0;
        if (!parse_double(args, v) || v < 0 || v > 360) {
            push_error(-222, "Data out of range");
            return std::nullopt;
        }
        c->phase_deg = std::round(v / phase_step_deg()) * phase_step_deg();
        return std::nullopt;
    }
    if (rest.size() == 2 && kw(rest[0], "PHASe") &&
        (kw(rest[1], "INITiate") || kw(rest[1], "SYNChronize")) && !query) {
        ++phase_syncs_;
        return std::nullopt;
    }
    return undefined();
}

std::optional<std::string> emulated_generator::siglent(const std::vector<std::string>& h,
                                                       const std::string& args, bool query) {
    // The SDG has no error queue: an unknown or malformed command is only
    // recorded here (and shows in the read-back of the channel state).
    const auto ignored = [&]() -> std::optional<std::string> {
        push_error(-113, "Undefined header");
        return std::nullopt;
    };
    if (h.size() == 1 && upper(h[0]) == "EQPHASE" && !query) {
        ++phase_syncs_;
        return std::nullopt;
    }
    if (h.size() == 1 && kw(h[0], "COUPling")) {
        const auto v = split(args, ',');
        if (v.size() == 2 && upper(v[1]) == "OFF") {
            const std::string k = upper(v[0]);
            if (k == "TRACE") tracking_ = false;
            if (k == "FCOUP" || k == "PCOUP" || k == "ACOUP") coupling_ = false;
        }
        return std::nullopt;
    }
    if (h.size() == 1 && upper(h[0]) == "MODE") {
        if (query)
            return "MODE " + (phase_locked_ ? behaviour_.siglent_mode_spelling : "INDEPENDENT");
        const std::string a = upper(trim(args));
        if (a == upper(behaviour_.siglent_mode_spelling))
            phase_locked_ = true;
        else if (a == "INDEPENDENT")
            phase_locked_ = false;
        else
            return ignored();
        return std::nullopt;
    }
    if (h.size() == 1 && (kw(h[0], "ROSCillator") || upper(h[0]) == "ROSC")) {
        if (query)
            return std::string("ROSC ") + (external_ref_ ? "EXT" : "INT") + ",10MOUT," +
                   (reference_out_ ? "ON" : "OFF");
        const auto v = split(args, ',');
        if (v.size() == 1 && upper(v[0]) == "INT")
            external_ref_ = false;
        else if (v.size() == 1 && upper(v[0]) == "EXT")
            external_ref_ = true;
        else if (v.size() != 2 || upper(v[0]) != "10MOUT" || !on_off(v[1], reference_out_))
            return ignored();
        return std::nullopt;
    }
    if (h.size() != 2 || upper(h[0]).size() < 2 || upper(h[0])[0] != 'C') return ignored();
    const int n = std::atoi(h[0].c_str() + 1);
    if (n < 1 || n > channels()) return ignored();
    channel_state& c = channels_[static_cast<std::size_t>(n - 1)];
    if (kw(h[1], "OUTPut") || upper(h[1]) == "OUTP") {
        if (query)
            return "C" + std::to_string(n) + ":OUTP " + (c.output ? "ON" : "OFF") + ",LOAD," +
                   (c.load_ohm == 0 ? std::string("HZ") : format_scpi_number(c.load_ohm)) +
                   ",PLRT,NOR";
        const auto v = split(args, ',');
        for (std::size_t i = 0; i < v.size(); ++i) {
            if (upper(v[i]) == "LOAD" && i + 1 < v.size()) {
                bool ok = false;
                const double l = load_value(v[++i], ok);
                if (!ok) return ignored();
                c.load_ohm = l;
            } else if (!on_off(v[i], c.output)) {
                return ignored();
            }
        }
        return std::nullopt;
    }
    if ((upper(h[1]) == "BTWV" || upper(h[1]) == "SWWV" || upper(h[1]) == "MDWV") && !query) {
        const auto v = split(args, ',');
        if (v.size() != 2 || upper(v[0]) != "STATE") return ignored();
        bool& flag = upper(h[1]) == "BTWV"   ? c.burst
                     : upper(h[1]) == "SWWV" ? c.sweep
                                             : c.modulation;
        if (!on_off(v[1], flag)) return ignored();
        return std::nullopt;
    }
    if (upper(h[1]) == "BSWV" || upper(h[1]) == "BASIC_WAVE") {
        if (query) {
            const double f = read_frequency(n);
            char peri[32], rms[32];
            std::snprintf(peri, sizeof peri, "%gS", 1.0 / f);
            std::snprintf(rms, sizeof rms, "%gVrms", c.amplitude_vpp / (2.0 * std::sqrt(2.0)));
            return "C" + std::to_string(n) + ":BSWV WVTP," +
                   (c.function == "SIN" ? "SINE" : c.function) + ",FRQ," + format_scpi_number(f) +
                   "HZ,PERI," + peri + ",AMP," + format_scpi_number(c.amplitude_vpp) +
                   "V,AMPVRMS," + rms + ",OFST," + format_scpi_number(c.offset_v) + "V,HLEV," +
                   format_scpi_number(c.offset_v + c.amplitude_vpp / 2) + "V,LLEV," +
                   format_scpi_number(c.offset_v - c.amplitude_vpp / 2) + "V,PHSE," +
                   format_scpi_number(c.phase_deg);
        }
        const auto v = split(args, ',');
        channel_state next = c;
        for (std::size_t i = 0; i + 1 < v.size(); i += 2) {
            const std::string key = upper(v[i]);
            double x = 0;
            const bool numeric = parse_double(v[i + 1], x);
            if (key == "WVTP")
                next.function = upper(v[i + 1]) == "SINE" ? "SIN" : upper(v[i + 1]);
            else if (key == "FRQ" && numeric && x >= 1e-6 && x <= max_sine_hz())
                next.frequency_hz = x;
            else if (key == "AMP" && numeric)
                next.amplitude_vpp = x;
            else if (key == "OFST" && numeric)
                next.offset_v = x;
            else if (key == "PHSE" && numeric && x >= 0 && x <= 360)
                next.phase_deg = wrap360(std::round(x / phase_step_deg()) * phase_step_deg());
            else
                return ignored();
        }
        if (v.size() % 2 != 0) return ignored();
        c = next;
        return std::nullopt;
    }
    return ignored();
}

} // namespace dtof::drivers
