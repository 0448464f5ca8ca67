#include "dtof/drivers/usb_camera.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

namespace {

[[noreturn]] void bad(const std::string& what) {
    throw camera_error(camera_error::kind::bad_descriptor, "camera descriptor: " + what);
}

std::string lower(std::string s) {
    for (auto& c : s)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string trim(const std::string& s) {
    std::size_t a = 0, b = s.size();
    while (a < b && std::isspace(static_cast<unsigned char>(s[a])))
        ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1])))
        --b;
    return s.substr(a, b - a);
}

long long integer(const std::string& key, const std::string& v, long long lo, long long hi) {
    char* end = nullptr;
    const long long x = std::strtoll(v.c_str(), &end, 0); // 0x.. hexadecimal accepted
    if (v.empty() || *end != '\0' || x < lo || x > hi)
        bad("\"" + key + "\" is \"" + v + "\", expected an integer in " + std::to_string(lo) +
            ".." + std::to_string(hi));
    return x;
}

double real(const std::string& key, const std::string& v) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(x))
        bad("\"" + key + "\" is \"" + v + "\", expected a number");
    return x;
}

} // namespace

usb_camera_descriptor parse_camera_descriptor(std::string_view text) {
    std::string body(text);
    std::error_code ec;
    if (body.find('=') == std::string::npos && std::filesystem::is_regular_file(body, ec)) {
        std::ifstream in(body);
        std::stringstream ss;
        ss << in.rdbuf();
        body.clear();
        std::string line;
        while (std::getline(ss, line)) {
            if (const auto h = line.find('#'); h != std::string::npos) line.erase(h);
            body += line + ",";
        }
    }
    usb_camera_descriptor d;
    bool have_vid = false, have_pid = false, have_w = false, have_h = false;
    std::stringstream items(body);
    std::string item;
    while (std::getline(items, item, ',')) {
        item = trim(item);
        if (item.empty()) continue;
        const auto eq = item.find('=');
        if (eq == std::string::npos) bad("\"" + item + "\" is not key=value");
        const std::string key = lower(trim(item.substr(0, eq))), v = trim(item.substr(eq + 1));
        if (key == "vid")
            d.vendor_id = static_cast<std::uint16_t>(integer(key, v, 0, 0xFFFF)), have_vid = true;
        else if (key == "pid")
            d.product_id = static_cast<std::uint16_t>(integer(key, v, 0, 0xFFFF)), have_pid = true;
        else if (key == "interface")
            d.interface_number = static_cast<std::uint8_t>(integer(key, v, 0, 255));
        else if (key == "endpoint") {
            d.endpoint = static_cast<std::uint8_t>(integer(key, v, 0x81, 0x8F));
        } else if (key == "width")
            d.width = static_cast<int>(integer(key, v, 1, 1 << 15)), have_w = true;
        else if (key == "height")
            d.height = static_cast<int>(integer(key, v, 1, 1 << 15)), have_h = true;
        else if (key == "header")
            d.header_bytes = static_cast<std::size_t>(integer(key, v, 0, 1 << 20));
        else if (key == "format") {
            const std::string f = lower(v);
            if (f == "u16le" || f == "u16")
                d.format = pixel_format::u16le;
            else if (f == "s16le" || f == "s16" || f == "int16")
                d.format = pixel_format::s16le;
            else
                bad("\"format\" is \"" + v + "\", expected u16le or s16le");
        } else if (key == "gain")
            d.gain_e_per_dn = real(key, v);
        else if (key == "offset")
            d.offset_dn = real(key, v);
        else if (key == "discard")
            d.discard_frames = static_cast<int>(integer(key, v, 0, 1000));
        else if (key == "sensor")
            d.sensor = static_cast<int>(integer(key, v, 0, 1));
        else if (key == "serial")
            d.serial = v;
        else if (key == "path")
            d.path = v;
        else if (key == "exposure") {
            d.fixed_exposure_s = real(key, v);
            if (!(d.fixed_exposure_s > 0)) bad("\"exposure\" must be positive (seconds)");
        } else if (key == "magic") {
            std::string h = lower(v);
            if (h.rfind("0x", 0) == 0) h.erase(0, 2);
            if (h.empty() || h.size() % 2 ||
                h.find_first_not_of("0123456789abcdef") != std::string::npos)
                bad("\"magic\" is \"" + v + "\", expected hexadecimal bytes (e.g. 0x5aa5)");
            for (std::size_t i = 0; i < h.size(); i += 2)
                d.magic.push_back(
                    static_cast<std::uint8_t>(std::stoi(h.substr(i, 2), nullptr, 16)));
        } else
            bad("unknown key \"" + key +
                "\"; known: vid, pid, interface, endpoint, width, height, header, format, gain, "
                "offset, discard, sensor, serial, path, magic, exposure");
    }
    if (!have_vid || !have_pid)
        bad("\"vid\" and \"pid\" are required (e.g. vid=0x1c28,pid=0xc012)");
    if (!have_w || !have_h)
        bad("\"width\" and \"height\" are required (e.g. width=160,height=120)");
    if (!(d.gain_e_per_dn > 0)) bad("\"gain\" must be positive");
    if (d.magic.size() > d.header_bytes)
        bad("\"magic\" has " + std::to_string(d.magic.size()) + " bytes but \"header\" only " +
            std::to_string(d.header_bytes) + ": the magic is part of the header");
    return d;
}

frame decode_raw_frame(std::span<const std::uint8_t> bytes, const usb_camera_descriptor& d) {
    const std::size_t want = d.frame_bytes();
    if (bytes.size() < want)
        throw camera_error(camera_error::kind::short_frame,
                           "camera frame: received " + std::to_string(bytes.size()) + " of " +
                               std::to_string(want) + " bytes (" + std::to_string(d.header_bytes) +
                               " header + " + std::to_string(d.width) + " x " +
                               std::to_string(d.height) +
                               " x 2); the stream does not match the descriptor or the transfer "
                               "was cut");
    if (bytes.size() > want)
        throw camera_error(camera_error::kind::bad_frame,
                           "camera frame: received " + std::to_string(bytes.size()) +
                               " bytes, more than the " + std::to_string(want) +
                               " of one frame; check width, height and header in the descriptor");
    for (std::size_t i = 0; i < d.magic.size(); ++i)
        if (bytes[i] != d.magic[i]) {
            char b[96];
            std::snprintf(b, sizeof b, "byte %zu is 0x%02x where the header magic has 0x%02x", i,
                          bytes[i], d.magic[i]);
            throw camera_error(camera_error::kind::bad_frame,
                               std::string("camera frame: ") + b +
                                   "; the stream is misaligned (a frame began mid-transfer) or "
                                   "the descriptor's magic is wrong");
        }
    frame f;
    f.difference_e = image_buffer<float>(d.width, d.height);
    const std::size_t n = f.difference_e.pixels.size();
    const std::uint8_t* p = bytes.data() + d.header_bytes;
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint16_t u = static_cast<std::uint16_t>(p[2 * i] | (p[2 * i + 1] << 8));
        const double dn = d.format == pixel_format::u16le
                              ? static_cast<double>(u)
                              : static_cast<double>(static_cast<std::int16_t>(u));
        f.difference_e.pixels[i] = static_cast<float>(d.gain_e_per_dn * (dn - d.offset_dn));
    }
    return f;
}

std::size_t frame_transfer_bytes(const usb_camera_descriptor& d, std::size_t max_packet_size) {
    const std::size_t m = max_packet_size == 0 ? 1 : max_packet_size;
    return (d.frame_bytes() + m - 1) / m * m;
}

usb_camera::usb_camera(const usb_context& ctx, usb_camera_descriptor d, hook on_start, hook on_stop)
    : ctx_(&ctx), d_(d), on_start_(std::move(on_start)), on_stop_(std::move(on_stop)) {}

usb_camera::~usb_camera() {
    try {
        stop();
    } catch (...) {
        // A camera that is gone cannot be stopped; nothing else to do.
    }
}

std::string usb_camera::describe() const {
    char b[64];
    std::snprintf(b, sizeof b, "USB camera %04x:%04x endpoint 0x%02x", d_.vendor_id, d_.product_id,
                  d_.endpoint);
    std::string s = b;
    if (!d_.serial.empty()) s += " serial " + d_.serial;
    if (!d_.path.empty()) s += " path " + d_.path;
    s += d_.fixed_exposure_s > 0
             ? ", exposure fixed at " + std::to_string(d_.fixed_exposure_s) + " s (descriptor)"
             : ", exposure not programmed over USB (recorded as requested, unverified)";
    return s;
}

void usb_camera::open() {
    if (dev_) return;
    usb_match m;
    m.vendor_id = d_.vendor_id;
    m.product_id = d_.product_id;
    std::vector<usb_device_info> found;
    for (auto& i : ctx_->enumerate(m, !d_.serial.empty()))
        if ((d_.serial.empty() || i.serial_number == d_.serial) &&
            (d_.path.empty() || i.port_path == d_.path))
            found.push_back(i);
    if (found.empty())
        throw camera_error(camera_error::kind::bad_descriptor,
                           describe() + ": no such device on the USB bus (is it connected and "
                                        "powered? 'dtof devices' lists what is visible)");
    if (found.size() > 1)
        throw camera_error(camera_error::kind::bad_descriptor,
                           describe() + ": " + std::to_string(found.size()) +
                               " identical cameras are connected; add serial=... or path=... to "
                               "the descriptor ('dtof devices' lists them)");
    dev_ = std::make_unique<usb_device>(*ctx_, found.front());
    for (const auto& itf : found.front().interfaces)
        for (const auto& ep : itf.endpoints)
            if (ep.address == d_.endpoint && ep.max_packet_size) max_packet_ = ep.max_packet_size;
    claim_ = dev_->claim(d_.interface_number, true);
}

void usb_camera::set_exposure(double seconds) {
    if (!(seconds > 0))
        throw camera_error(camera_error::kind::bad_frame,
                           describe() + ": exposure must be positive");
    if (d_.fixed_exposure_s > 0 &&
        std::fabs(seconds - d_.fixed_exposure_s) > 1e-9 * d_.fixed_exposure_s)
        throw camera_error(camera_error::kind::bad_descriptor,
                           describe() + ": the capture needs an exposure of " +
                               std::to_string(seconds) + " s but this camera runs at " +
                               std::to_string(d_.fixed_exposure_s) +
                               " s and cannot be programmed over USB");
    exposure_s_ = d_.fixed_exposure_s > 0 ? d_.fixed_exposure_s : seconds;
}

void usb_camera::start() {
    open();
    if (on_start_) on_start_(*dev_);
    started_ = true;
    sequence_ = 0;
}

void usb_camera::trigger(const exposure_request& request) {
    if (!started_)
        throw camera_error(camera_error::kind::not_started,
                           describe() + ": trigger before start()");
    pending_ = request;
    triggered_ = true;
}

frame usb_camera::read_frame(std::chrono::milliseconds timeout) {
    if (!started_ || !triggered_)
        throw camera_error(camera_error::kind::not_started,
                           describe() + ": read_frame without start() and trigger()");
    triggered_ = false;
    // Whole packets: a padded last packet fits and is judged by the frame check.
    async_bulk_transfer xfer(*dev_, d_.endpoint, frame_transfer_bytes(d_, max_packet_));
    std::vector<std::uint8_t> bytes;
    double start_s = 0.0;
    for (int i = 0; i <= d_.discard_frames; ++i) {
        // The stream runs free: the kept frame's exposure is taken to begin
        // when its transfer is submitted (host clock, after this exposure's
        // phase sync; accurate to one frame period, not a hardware timestamp).
        start_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - pending_.phase_origin)
                .count();
        xfer.submit(timeout);
        bytes = xfer.wait(timeout);
    }
    frame f = decode_raw_frame(bytes, d_);
    f.exposure_s = exposure_s_;
    f.start_s = start_s;
    f.sequence = sequence_++;
    return f;
}

void usb_camera::stop() {
    if (!started_) return;
    started_ = false;
    if (on_stop_ && dev_ && !dev_->lost()) on_stop_(*dev_);
}

} // namespace dtof::drivers
