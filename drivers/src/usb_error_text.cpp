#include "dtof/drivers/usb_error_text.hpp"

#include <cstdio>

#include <libusb.h>

#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

namespace {

std::string hex4(std::uint16_t v) {
    char b[8];
    std::snprintf(b, sizeof b, "%04x", v);
    return b;
}

std::string hex2(int v) {
    char b[8];
    std::snprintf(b, sizeof b, "0x%02x", v & 0xff);
    return b;
}

std::string subject(const usb_operation& op) {
    std::string s = op.what.empty() ? std::string("USB operation") : op.what;
    if (!op.device.empty())
        s += " on " + op.device;
    else if (op.vendor_id != 0 || op.product_id != 0)
        s += " on " + hex4(op.vendor_id) + ":" + hex4(op.product_id);
    if (op.interface_number >= 0) s += ", interface " + std::to_string(op.interface_number);
    if (op.endpoint >= 0) s += ", endpoint " + hex2(op.endpoint);
    return s;
}

std::string udev_rule(const usb_operation& op) {
    std::string rule = "SUBSYSTEM==\"usb\", ATTR{idVendor}==\"" +
                       (op.vendor_id != 0 ? hex4(op.vendor_id) : std::string("<vid>")) + "\"";
    if (op.product_id != 0) rule += ", ATTR{idProduct}==\"" + hex4(op.product_id) + "\"";
    rule += ", MODE=\"0666\"";
    return rule;
}

} // namespace

std::string explain_libusb_error(int code, const usb_operation& op) {
    const std::string what = subject(op);
    const std::string name = libusb_error_name(code);
    switch (code) {
    case LIBUSB_ERROR_ACCESS:
        return what + ": permission denied (" + name +
               "). Grant access with a udev rule: put the line\n    " + udev_rule(op) +
               "\ninto /etc/udev/rules.d/50-dtof.rules, run 'sudo udevadm control --reload-rules "
               "&& sudo udevadm trigger', then unplug and replug the device.";
    case LIBUSB_ERROR_BUSY: {
        std::string holder = op.holder.empty() ? std::string("another driver or program")
                                               : "the kernel driver '" + op.holder + "'";
        std::string s = what + ": the interface is claimed by " + holder + " (" + name + "). ";
        if (op.holder == "usbtmc")
            s += "Detach it ('sudo rmmod usbtmc', or blacklist it in /etc/modprobe.d/) or let "
                 "dtof detach it when claiming, ";
        else
            s += "Detach the kernel driver when claiming, ";
        s += "and close any other program (a VISA session, another dtof) that has the device open.";
        return s;
    }
    case LIBUSB_ERROR_TIMEOUT:
        return what + ": no answer within " + std::to_string(op.timeout.count()) + " ms (" + name +
               "). Check that the device is powered, connected and not waiting in a front-panel "
               "menu; slow operations may need a longer timeout.";
    case LIBUSB_ERROR_NO_DEVICE:
        return what + ": the device is gone (" + name +
               "): it was unplugged, powered off or reset. Reconnect it and start again.";
    case LIBUSB_ERROR_PIPE:
        return what + ": the endpoint stalled (" + name +
               "): the device refused the transfer or request. The halt is cleared with "
               "libusb_clear_halt; if it keeps happening, send a device clear (USBTMC "
               "INITIATE_CLEAR) or power-cycle the device.";
    case LIBUSB_ERROR_NOT_FOUND:
        return what + ": not found (" + name +
               "): the interface or endpoint does not exist, or the interface is not claimed.";
    case LIBUSB_ERROR_NOT_SUPPORTED:
        return what + ": not supported on this system (" + name +
               "). Inside a container, pass the USB bus through (e.g. --device /dev/bus/usb); "
               "usbfs must be available under /dev/bus/usb.";
    case LIBUSB_ERROR_OVERFLOW:
        return what + ": the device sent more data than requested (" + name +
               "): host and device disagree on the message size.";
    case LIBUSB_ERROR_NO_MEM:
        return what + ": out of memory (" + name + ").";
    case LIBUSB_ERROR_INTERRUPTED:
        return what + ": interrupted by a signal (" + name + "); try again.";
    case LIBUSB_ERROR_INVALID_PARAM:
        return what + ": invalid parameter (" + name + "): a driver bug; please report it.";
    case LIBUSB_ERROR_IO:
        return what + ": input/output error (" + name +
               "): check the cable and hub; a device that keeps failing may need a power cycle.";
    default:
        return what + ": " + name + " (" + libusb_strerror(code) + ").";
    }
}

void throw_libusb_error(int code, const usb_operation& op) {
    const std::string msg = explain_libusb_error(code, op);
    switch (code) {
    case LIBUSB_ERROR_ACCESS:
        throw usb_access_denied(code, msg);
    case LIBUSB_ERROR_BUSY:
        throw usb_busy(code, msg);
    case LIBUSB_ERROR_PIPE:
        throw endpoint_stalled(code, msg);
    case LIBUSB_ERROR_TIMEOUT:
        throw timeout_error(msg);
    case LIBUSB_ERROR_NO_DEVICE:
        throw device_lost(msg);
    default:
        throw usb_error(code, msg);
    }
}

} // namespace dtof::drivers
