#pragma once
// A camera that streams raw 16-bit frames over one USB bulk IN endpoint, in
// a format given by a descriptor: vendor/product id, interface, endpoint,
// width x height, a fixed number of header bytes before each frame, and the
// pixel format of A - B (unsigned or signed 16-bit little-endian). Exactly one
// frame is read per exposure; a short transfer is rejected.
//
// This backend does not speak any vendor protocol. In particular the PMD
// CamBoard nano's own USB protocol is not public: it is usable here only if
// its stream format is known and configured, with any vendor start/stop
// requests supplied through the on_start / on_stop hooks.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "camera.hpp"
#include "usb_context.hpp"
#include "usb_device.hpp"

namespace dtof::drivers {

enum class pixel_format {
    u16le, ///< unsigned 16-bit little-endian: electrons = gain * (dn - offset)
    s16le, ///< signed 16-bit little-endian two's complement: electrons = gain * (dn - offset)
};

struct usb_camera_descriptor {
    std::uint16_t vendor_id = 0;
    std::uint16_t product_id = 0;
    std::uint8_t interface_number = 0;
    std::uint8_t endpoint = 0x81; ///< bulk IN endpoint address
    int width = 0;
    int height = 0;
    std::size_t header_bytes = 0; ///< bytes before the pixels of every frame (skipped)
    pixel_format format = pixel_format::s16le;
    double gain_e_per_dn = 1.0; ///< electrons per digital number
    double offset_dn = 0.0;     ///< digital number of A - B = 0
    int discard_frames = 0;     ///< frames dropped after each trigger (exposed before settling)
    int sensor = 0;             ///< which sensor of a dual-sensor rig
    std::string serial;         ///< USB serial number to open (two identical cameras)
    std::string path;           ///< or the bus path ("1-2.3", see 'dtof devices')
    /// Bytes every frame starts with (within the header), checked so a
    /// misaligned stream is an error instead of a silently shifted image.
    std::vector<std::uint8_t> magic;
    /// The exposure the camera runs at when it cannot be programmed over USB
    /// [s]; 0: unknown. A request for another exposure is then an error, and
    /// a frame records this value, never the request.
    double fixed_exposure_s = 0.0;

    std::size_t frame_bytes() const {
        return header_bytes +
               static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 2;
    }
};

/// Parses "vid=0x1c28,pid=0xc012,interface=0,endpoint=0x82,width=160,height=120,
/// header=0,format=s16le[,gain=..][,offset=..][,discard=..][,sensor=..]
/// [,serial=..][,path=..][,magic=HEX][,exposure=SECONDS]"; the
/// text may also be the path of a file holding the same keys (commas or
/// newlines between them, '#' starts a comment). Throws camera_error
/// (bad_descriptor) naming the key.
usb_camera_descriptor parse_camera_descriptor(std::string_view text);

/// Decodes one raw frame; throws camera_error short_frame (fewer bytes than
/// the descriptor's frame) or bad_frame (more, or not starting with the
/// descriptor's magic bytes: the stream is misaligned).
frame decode_raw_frame(std::span<const std::uint8_t> bytes, const usb_camera_descriptor& d);

/// The buffer of one frame's bulk transfer: the frame rounded up to whole
/// packets of `max_packet_size`, so a device that pads its last packet is
/// read whole (and reported as bad_frame) instead of overflowing the buffer.
std::size_t frame_transfer_bytes(const usb_camera_descriptor& d, std::size_t max_packet_size);

class usb_camera : public camera {
  public:
    using hook = std::function<void(usb_device&)>;
    usb_camera(const usb_context& ctx, usb_camera_descriptor d, hook on_start = {},
               hook on_stop = {});
    ~usb_camera() override;

    std::string describe() const override;
    int width() const override { return d_.width; }
    int height() const override { return d_.height; }
    int sensor() const override { return d_.sensor; }
    void open() override;
    void set_exposure(double seconds) override;
    void start() override;
    void trigger(const exposure_request& request) override;
    frame read_frame(std::chrono::milliseconds timeout) override;
    void stop() override;

  private:
    const usb_context* ctx_;
    usb_camera_descriptor d_;
    hook on_start_, on_stop_;
    std::unique_ptr<usb_device> dev_;
    claimed_interface claim_;
    bool started_ = false;
    std::size_t max_packet_ = 512;
    double exposure_s_ = 0.0;
    exposure_request pending_{};
    bool triggered_ = false;
    std::uint64_t sequence_ = 0;
};

} // namespace dtof::drivers
