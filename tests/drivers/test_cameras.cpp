// Camera backends: the stream descriptor, the raw-frame decoder (bytes
// written by hand), the replay of a capture, the simulated camera's
// composition of checkerboard sites.
#include <doctest/doctest.h>

#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/replay_camera.hpp>
#include <dtof/drivers/simulated_camera.hpp>
#include <dtof/drivers/usb_camera.hpp>

#include <fstream>

#include "temp_folder.hpp"

using namespace dtof::drivers;
using bytes = std::vector<std::uint8_t>;

namespace {
camera_error::kind camera_reason(const std::function<void()>& f) {
    try {
        f();
    } catch (const camera_error& e) {
        return e.reason();
    }
    FAIL("no camera_error");
    return camera_error::kind::bad_frame;
}
} // namespace

TEST_CASE("camera descriptor from text and from a file") {
    const auto d = parse_camera_descriptor(
        "vid=0x1c28, pid=0xC012, interface=1, endpoint=0x82, width=160, height=120, header=32, "
        "format=u16le, gain=25, offset=32768, discard=1");
    CHECK(d.vendor_id == 0x1C28);
    CHECK(d.product_id == 0xC012);
    CHECK(d.interface_number == 1);
    CHECK(d.endpoint == 0x82);
    CHECK(d.width == 160);
    CHECK(d.height == 120);
    CHECK(d.header_bytes == 32);
    CHECK(d.format == pixel_format::u16le);
    CHECK(d.gain_e_per_dn == 25.0);
    CHECK(d.offset_dn == 32768.0);
    CHECK(d.discard_frames == 1);
    CHECK(d.frame_bytes() == 32 + 160 * 120 * 2);

    dtof::drivers::test::temp_folder tmp;
    const auto file = tmp.path / "cam.txt";
    std::ofstream(file)
        << "# a camera\nvid=0x1234\npid=0x0001\nwidth=4 # pixels\nheight=2\nformat=s16le\n";
    const auto f = parse_camera_descriptor(file.string());
    CHECK(f.vendor_id == 0x1234);
    CHECK(f.width == 4);
    CHECK(f.format == pixel_format::s16le);

    using k = camera_error::kind;
    CHECK(camera_reason([] { parse_camera_descriptor("pid=1,width=1,height=1"); }) ==
          k::bad_descriptor);
    CHECK(camera_reason([] {
              parse_camera_descriptor("vid=1,pid=1,width=1,height=1,colour=red");
          }) == k::bad_descriptor);
    CHECK(camera_reason([] {
              parse_camera_descriptor("vid=1,pid=1,width=1,height=1,format=f32");
          }) == k::bad_descriptor);
    CHECK(camera_reason([] { parse_camera_descriptor("vid=1,pid=1,width=0,height=1"); }) ==
          k::bad_descriptor);
    CHECK(camera_reason([] { parse_camera_descriptor("vid=0x10000,pid=1,width=1,height=1"); }) ==
          k::bad_descriptor);
}

TEST_CASE("raw frames: header skipped, little-endian pixels, exact size") {
    usb_camera_descriptor d;
    d.width = 2;
    d.height = 2;
    d.header_bytes = 4;
    d.format = pixel_format::s16le;
    d.gain_e_per_dn = 2.0;
    const bytes signed_frame = {0xAA, 0xBB, 0xCC, 0xDD, 0x01, 0x00,
                                0xFF, 0xFF, 0x00, 0x80, 0xFF, 0x7F};
    const auto f = decode_raw_frame(signed_frame, d);
    REQUIRE(f.difference_e.pixels.size() == 4);
    CHECK(f.width() == 2);
    CHECK(f.height() == 2);
    CHECK(f.difference_e.pixels[0] == 2.0f);
    CHECK(f.difference_e.pixels[1] == -2.0f);
    CHECK(f.difference_e.pixels[2] == -65536.0f);
    CHECK(f.difference_e.pixels[3] == 65534.0f);

    d.format = pixel_format::u16le;
    d.gain_e_per_dn = 1.0;
    d.offset_dn = 32768.0;
    const auto u = decode_raw_frame(signed_frame, d);
    CHECK(u.difference_e.pixels[0] == -32767.0f);
    CHECK(u.difference_e.pixels[1] == 32767.0f);
    CHECK(u.difference_e.pixels[2] == 0.0f);
    CHECK(u.difference_e.pixels[3] == -1.0f);

    using k = camera_error::kind;
    CHECK(camera_reason([&] {
              decode_raw_frame(bytes(signed_frame.begin(), signed_frame.end() - 1), d);
          }) == k::short_frame);
    bytes longer = signed_frame;
    longer.push_back(0);
    CHECK(camera_reason([&] { decode_raw_frame(longer, d); }) == k::bad_frame);
}

TEST_CASE("a USB camera that is not on the bus is reported as such") {
    try {
        usb_context ctx;
        usb_camera_descriptor d;
        d.vendor_id = 0xDEAD; // not a registered vendor
        d.product_id = 0xBEEF;
        d.width = 2;
        d.height = 2;
        usb_camera cam(ctx, d);
        CHECK(camera_reason([&] { cam.open(); }) == camera_error::kind::bad_descriptor);
    } catch (const usb_error& e) {
        MESSAGE("no libusb here: " << e.what());
    }
}

TEST_CASE("the replay camera plays its sensor's planes in order, then stops") {
    dtof::capture cap;
    cap.meta.width = 2;
    cap.meta.height = 1;
    cap.meta.exposure_s = 1e-3;
    for (int j = 0; j < 3; ++j) {
        dtof::subframe s;
        s.plane = j;
        s.sensor = j % 2;
        cap.meta.subframes.push_back(s);
    }
    cap.raw = dtof::raw_planes{3, 1, 2, {10, 11, 20, 21, 30, 31}};
    replay_camera s0(cap, 0), s1(cap, 1);
    CHECK(s0.planes() == std::vector<int>{0, 2});
    CHECK(s1.planes() == std::vector<int>{1});
    s0.set_exposure(1e-3);
    s0.start();
    exposure_request r;
    r.planned_start_s = 0.25;
    s0.trigger(r);
    auto a = s0.read_frame(std::chrono::milliseconds(1));
    CHECK(a.difference_e.pixels == std::vector<float>{10, 11});
    CHECK(a.width() == 2);
    CHECK(a.height() == 1);
    CHECK(a.start_s == 0.25);
    s0.trigger(r);
    CHECK(s0.read_frame(std::chrono::milliseconds(1)).difference_e.pixels ==
          std::vector<float>{30, 31});
    s0.trigger(r);
    CHECK(camera_reason([&] { s0.read_frame(std::chrono::milliseconds(1)); }) ==
          camera_error::kind::end_of_stream);
    CHECK(camera_reason([&] { s1.set_exposure(2e-3); }) == camera_error::kind::bad_frame);
    CHECK(camera_reason([&] {
              replay_camera c(cap, 0);
              c.read_frame(std::chrono::milliseconds(1));
          }) == camera_error::kind::not_started);
}

TEST_CASE("the simulated camera composes checkerboard sites from per-subframe renders") {
    // Each subframe renders a constant plane: its phase in radians.
    auto render = compose_subframes(
        [](const dtof::subframe& s, double) {
            rendered_plane p;
            p.difference_e = dtof::image_buffer<float>(3, 2, static_cast<float>(s.phase_rad));
            return p;
        },
        3, 2);
    simulated_camera cam(render, 3, 2);
    cam.set_exposure(1e-3);
    cam.start();
    exposure_request r;
    dtof::subframe even, odd;
    even.pixels = dtof::pixel_set::even;
    even.phase_rad = 1.0;
    odd.pixels = dtof::pixel_set::odd;
    odd.phase_rad = 2.0;
    r.subframes = {even, odd};
    r.planned_start_s = 0.5;
    cam.trigger(r);
    const auto f = cam.read_frame(std::chrono::milliseconds(1));
    // (x + y) % 2 == 0 is even: row 0 = e o e, row 1 = o e o.
    CHECK(f.difference_e.pixels == std::vector<float>{1, 2, 1, 2, 1, 2});
    CHECK(f.difference_e(1, 0) == 2.0f);
    CHECK(f.start_s == 0.5);
    CHECK(f.exposure_s == 1e-3);
    CHECK_FALSE(f.has_intensity());
    // A camera for sensor 1 finds nothing of this exposure.
    simulated_camera other(render, 3, 2, 1);
    other.set_exposure(1e-3);
    other.start();
    other.trigger(r);
    CHECK(camera_reason([&] { other.read_frame(std::chrono::milliseconds(1)); }) ==
          camera_error::kind::bad_frame);
}

TEST_CASE("a misaligned stream is recognised by the header magic") {
    const auto d = parse_camera_descriptor(
        "vid=0x1c28,pid=0xc012,width=2,height=1,header=4,format=u16le,magic=0x5AA5");
    REQUIRE(d.magic == bytes{0x5A, 0xA5});
    const bytes good = {0x5A, 0xA5, 0x00, 0x00, 0x01, 0x00, 0x02, 0x00};
    CHECK(decode_raw_frame(good, d).difference_e.pixels == std::vector<float>{1.0f, 2.0f});
    // The same bytes two positions late: the frame began mid-transfer.
    const bytes shifted = {0x02, 0x00, 0x5A, 0xA5, 0x00, 0x00, 0x01, 0x00};
    try {
        decode_raw_frame(shifted, d);
        FAIL("a shifted frame was decoded");
    } catch (const camera_error& e) {
        CHECK(e.reason() == camera_error::kind::bad_frame);
        CHECK(std::string(e.what()).find("misaligned") != std::string::npos);
    }
    CHECK(camera_reason([] {
              parse_camera_descriptor("vid=1,pid=2,width=2,height=1,header=1,magic=0x5AA5");
          }) == camera_error::kind::bad_descriptor);
    CHECK(camera_reason([] {
              parse_camera_descriptor("vid=1,pid=2,width=2,height=1,magic=xyz");
          }) == camera_error::kind::bad_descriptor);
}

TEST_CASE("camera selection and exposure keys; transfers are whole packets") {
    const auto d = parse_camera_descriptor(
        "vid=0x1c28,pid=0xc012,width=160,height=120,serial=0005-1234,path=1-2.3,exposure=0.0015");
    CHECK(d.serial == "0005-1234");
    CHECK(d.path == "1-2.3");
    CHECK(d.fixed_exposure_s == 0.0015);
    CHECK(frame_transfer_bytes(d, 512) == 38400); // 160 x 120 x 2 = 75 packets
    auto h = d;
    h.header_bytes = 4;
    CHECK(frame_transfer_bytes(h, 512) == 38912); // 38404 rounded up to 76 packets
    CHECK(frame_transfer_bytes(h, 64) == 38464);
    try {
        usb_context ctx;
        usb_camera cam(ctx, d);
        CHECK(camera_reason([&] { cam.set_exposure(0.002); }) ==
              camera_error::kind::bad_descriptor);
        CHECK_NOTHROW(cam.set_exposure(0.0015));
        CHECK(cam.describe().find("exposure fixed") != std::string::npos);
        CHECK(cam.describe().find("serial 0005-1234") != std::string::npos);
    } catch (const usb_error& e) {
        MESSAGE("no libusb here: " << e.what());
    }
}
