#pragma once
// The supported generator dialects, as one open list. An entry says how to
// recognise its instruments (the manufacturer and model of *IDN?, and the
// USB ids and strings `dtof devices` sees), lists the models' published
// limits and makes the dialect. Everything that needs to know which
// generators exist asks here: dialect_for, make_dialect, limits_for,
// classify_device, `dtof capture --generator emulated:NAME` and the
// messages naming the supported instruments.
//
// To add a dialect: a file drivers/src/dialects/NAME.cpp with the dialect
// class and its entry, and one entry in the list of
// drivers/src/dialects/registry.cpp (see drivers/README.md).
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scpi_dialect.hpp"

namespace dtof::drivers {

/// One model's published limits (its datasheet).
struct model_row {
    std::string_view model; ///< as *IDN? reports it, upper case: "33622A"
    double max_sine_hz = 0.0;
    double phase_resolution_deg = 0.0;
};

struct dialect_entry {
    generator_family family;      ///< its name, e.g. "keysight"
    std::string_view description; ///< "Keysight/Agilent 33500B and 33600A"
    /// *IDN? manufacturers (upper case); the identity's manufacturer contains one.
    std::vector<std::string_view> manufacturers;
    /// True for a model of this dialect, given in upper case: the model
    /// field of *IDN? ("DG1062Z"), or a word of a USB product string or
    /// serial number ("DG1000Z" of "DG1000Z Series").
    bool (*model_matches)(std::string_view model) = nullptr;
    /// USB vendor ids of the maker (a device of these vendors is at least an
    /// instrument to `dtof devices`).
    std::vector<std::uint16_t> usb_vendor_ids;
    /// USB vendor:product ids that are this generator whatever their strings.
    std::vector<std::pair<std::uint16_t, std::uint16_t>> usb_ids;
    /// The models' limits; the first is the family's default for the emulator.
    std::vector<model_row> models;
    std::unique_ptr<scpi_dialect> (*make)() = nullptr;
};

/// Every dialect, in the order they are tried.
const std::vector<dialect_entry>& dialect_registry();

/// The entry named `name` ("keysight"), or nullptr.
const dialect_entry* find_dialect(std::string_view name);

/// The entry of family `f`; throws driver_error when there is none.
const dialect_entry& dialect_of(generator_family f);

/// The first entry whose manufacturers and model match an *IDN? identity, or nullptr.
const dialect_entry* match_identity(const instrument_identity& id);

/// The first entry a USB device belongs to, by its ids or by a model named in
/// its product string or serial number; nullptr when none.
const dialect_entry* match_usb_device(std::uint16_t vendor_id, std::uint16_t product_id,
                                      std::string_view product, std::string_view serial);

/// True for the USB vendor id of a maker in the registry.
bool generator_vendor(std::uint16_t vendor_id);

/// The registry's names joined: "keysight, rigol or siglent" (separator
/// ", " and `last` before the final one).
std::string dialect_names(std::string_view separator = ", ", std::string_view last = " or ");

/// "Keysight/Agilent 33500B and 33600A, Rigol DG1000Z, and Siglent SDG X series".
std::string supported_generators();

} // namespace dtof::drivers
