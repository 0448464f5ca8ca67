#pragma once
// The errors of the driver library. Each names the device (vendor:product,
// bus, address, interface or endpoint) and the operation, and says what to do.
// Callers that must react differently catch the specific class: a lost device
// ends a capture, a timeout may be retried, a malformed USBTMC response means
// the instrument and host disagree on framing.
#include <cstdint>
#include <string>

#include <dtof/core/error.hpp>

namespace dtof::drivers {

/// Base of every error thrown by dtof::drivers.
class driver_error : public dtof::error {
  public:
    using dtof::error::error;
};

/// A libusb call failed; `code()` is the libusb error code (negative).
class usb_error : public driver_error {
  public:
    usb_error(int code, const std::string& what) : driver_error(what), code_(code) {}
    int code() const { return code_; }

  private:
    int code_;
};

/// LIBUSB_ERROR_ACCESS: the process may not open the device node; the message
/// gives the udev rule that grants access.
class usb_access_denied : public usb_error {
  public:
    using usb_error::usb_error;
};

/// LIBUSB_ERROR_BUSY: the interface is claimed by a kernel driver or another process.
class usb_busy : public usb_error {
  public:
    using usb_error::usb_error;
};

/// LIBUSB_ERROR_PIPE: the endpoint stalled (halt condition) or a control request was refused.
class endpoint_stalled : public usb_error {
  public:
    using usb_error::usb_error;
};

/// A transfer or a wait did not complete within its bound. Thrown by real and
/// emulated transports alike.
class timeout_error : public driver_error {
  public:
    using driver_error::driver_error;
};

/// The device disappeared (unplugged, powered off, reset): LIBUSB_ERROR_NO_DEVICE
/// or a hot-unplug event. Every later operation on the same handle throws it again.
class device_lost : public driver_error {
  public:
    using driver_error::driver_error;
};

/// A USBTMC message that breaks the framing of USBTMC 1.0, or a class request
/// the device refused. `reason()` says which rule was broken.
class usbtmc_error : public driver_error {
  public:
    enum class kind {
        short_header,            ///< fewer than 12 bytes received
        wrong_msg_id,            ///< MsgID is not DEV_DEP_MSG_IN (2)
        btag_mismatch,           ///< bTag differs from the request's
        btag_inverse_mismatch,   ///< byte 2 is not ~bTag
        transfer_size_too_large, ///< TransferSize exceeds what was requested
        short_payload,           ///< fewer payload bytes than TransferSize
        overlong_payload,        ///< more bytes than TransferSize plus alignment
        missing_eom,             ///< the message never ended (EOM) within its size bound
        reserved_attributes,     ///< bmTransferAttributes has reserved bits set
        reserved_bytes,          ///< a reserved header byte (3, 9, 10, 11) is not 0
        request_failed,          ///< a class control request returned a failure status
        still_pending,           ///< a CHECK_*_STATUS loop stayed PENDING past its bound
        message_too_long,        ///< a message to send or receive exceeds the configured limit
    };
    usbtmc_error(kind k, const std::string& what) : driver_error(what), kind_(k) {}
    kind reason() const { return kind_; }

  private:
    kind kind_;
};

/// The instrument reported an error (SCPI error queue), or it is not a
/// supported instrument, or it answered a query with something unparsable.
class instrument_error : public driver_error {
  public:
    using driver_error::driver_error;
};

/// A programmed setting read back differently from what was sent, beyond the
/// tolerance that keeps the frequency plan orthogonal.
class readback_mismatch : public instrument_error {
  public:
    using instrument_error::instrument_error;
};

/// A camera failure: bad descriptor, short frame, missing stream, wrong size.
class camera_error : public driver_error {
  public:
    enum class kind { bad_descriptor, short_frame, not_started, end_of_stream, bad_frame };
    camera_error(kind k, const std::string& what) : driver_error(what), kind_(k) {}
    kind reason() const { return kind_; }

  private:
    kind kind_;
};

/// The capture sequence cannot run as configured (layout, routes, plan, sizes).
class sequence_error : public driver_error {
  public:
    using driver_error::driver_error;
};

} // namespace dtof::drivers
