// dtof devices: the USB devices that are supported signal generators, other
// instruments or cameras, with what --generator and --camera need to name them.
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <dtof/drivers/device_role.hpp>
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/usb_context.hpp>

#include "hardware.hpp"

namespace dtof::tool {

using namespace dtof::drivers;

int run_devices(std::ostream& out, std::ostream& err) {
    (void)err;
    std::vector<usb_device_info> all;
    try {
        usb_context ctx;
        all = ctx.enumerate({}, true);
    } catch (const driver_error& e) {
        out << "No USB devices can be listed: " << e.what() << "\n";
        return 0;
    }
    int shown = 0;
    bool permission = false;
    for (const auto& d : all) {
        std::string kind;
        const auto role = classify_device(d);
        if (role == device_role::generator)
            kind = "generator ";
        else if (role == device_role::instrument)
            kind = "instrument";
        else if (role == device_role::camera)
            kind = "camera    ";
        else
            continue;
        ++shown;
        out << kind << "  " << d.id();
        if (!d.manufacturer.empty() || !d.product.empty())
            out << "  " << d.manufacturer << (d.manufacturer.empty() ? "" : " ") << d.product;
        if (!d.serial_number.empty()) out << "  serial " << d.serial_number;
        if (!d.port_path.empty()) out << "  path " << d.port_path;
        if (const auto* i = d.find_interface(usbtmc_interface_class, usbtmc_interface_subclass))
            out << "  [USBTMC interface " << int(i->number)
                << (i->interface_protocol == 1 ? ", USB488" : "") << "]";
        if (role == device_role::instrument) out << "  [not a supported signal generator]";
        if (role == device_role::camera)
            out << "  [PMD; its protocol is not public: use --camera usb:DESCRIPTOR with a known "
                   "stream "
                   "format]";
        out << "\n";
        if (!d.strings_note.empty()) {
            out << "    " << d.strings_note << "\n";
            permission = permission || d.strings_note.find("permission") != std::string::npos;
        }
    }
    if (shown == 0) {
        out << "No supported signal generator or camera found: ";
        if (all.empty()) {
            std::error_code ec;
            if (!std::filesystem::exists("/dev/bus/usb", ec))
                out << "no USB bus is visible (/dev/bus/usb is missing; inside a container, pass "
                       "the "
                       "bus through, e.g. --device /dev/bus/usb).\n";
            else
                out << "no USB devices are connected, or none can be seen (check the cable and "
                       "the permissions on /dev/bus/usb).\n";
        } else {
            out << all.size() << " USB device(s) present, none with a USBTMC interface or a known "
                << "vendor id (Keysight 0957, Rigol 1ab1, Siglent f4ec/f4ed, PMD 1c28).\n";
        }
    } else if (permission) {
        out << "Some devices could not be opened: add the udev rule shown above and replug them.\n";
    }
    return 0;
}

} // namespace dtof::tool
