#pragma once
// What a USB device is to dtof, from its ids and descriptor strings alone
// (no I/O): a supported signal generator, another instrument, a camera.
#include <string>

#include "usb_context.hpp"

namespace dtof::drivers {

/// What a USB device is to dtof.
enum class device_role {
    generator,  ///< a supported signal generator (a dialect of scpi_dialect.hpp matches it)
    instrument, ///< another USBTMC instrument or test-equipment vendor device (scope, meter...)
    camera,     ///< a PMD camera (vendor 1C28)
    other,
};

/// The role of a device from its ids and descriptor strings: a generator
/// when a dialect of the registry claims it (match_usb_device: its USB ids,
/// such as the Rigol DG1000Z's 1AB1:0642, or a model in its product string
/// or serial number: 335.., 336.., DG1..Z, SDG..); a USBTMC interface or a
/// generator maker's vendor id alone makes only an instrument (oscilloscopes
/// and meters of the same vendors).
device_role classify_device(const usb_device_info& d);

/// True when `selector` names the device: its serial number, its bus path
/// ("1-2.3") or "bus.address" ("1.4").
bool device_selected(const usb_device_info& d, const std::string& selector);

} // namespace dtof::drivers
