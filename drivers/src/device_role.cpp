#include "dtof/drivers/device_role.hpp"

#include <cstdint>

#include "dtof/drivers/dialect_registry.hpp"

namespace dtof::drivers {

namespace {

constexpr std::uint16_t vid_pmd = 0x1C28;

} // namespace

device_role classify_device(const usb_device_info& d) {
    if (d.vendor_id == vid_pmd) return device_role::camera;
    const bool usbtmc = d.find_interface(usbtmc_interface_class, usbtmc_interface_subclass);
    if (!usbtmc && !generator_vendor(d.vendor_id)) return device_role::other;
    if (match_usb_device(d.vendor_id, d.product_id, d.product, d.serial_number))
        return device_role::generator;
    return device_role::instrument;
}

bool device_selected(const usb_device_info& d, const std::string& selector) {
    if (selector.empty()) return false;
    if (!d.serial_number.empty() && d.serial_number == selector) return true;
    if (!d.port_path.empty() && d.port_path == selector) return true;
    return selector == std::to_string(d.bus) + "." + std::to_string(d.address);
}

} // namespace dtof::drivers
