#include "dtof/drivers/device_role.hpp"

#include <cctype>

#include <cstdint>

namespace dtof::drivers {

namespace {

constexpr std::uint16_t vid_keysight = 0x0957, vid_rigol = 0x1AB1, vid_siglent = 0xF4EC,
                        vid_siglent2 = 0xF4ED, vid_pmd = 0x1C28;

bool generator_vendor(std::uint16_t v) {
    return v == vid_keysight || v == vid_rigol || v == vid_siglent || v == vid_siglent2;
}

std::string lower(std::string s) {
    for (auto& c : s)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

bool generator_model(std::string s) {
    s = lower(s);
    // Keysight/Agilent Trueform 335xxB / 336xxA, Rigol DG1000Z, Siglent SDG.
    for (std::size_t i = 0; i + 5 <= s.size(); ++i) {
        const auto digits = [&](std::size_t at, std::size_t n) {
            for (std::size_t k = 0; k < n; ++k)
                if (at + k >= s.size() || !std::isdigit(static_cast<unsigned char>(s[at + k])))
                    return false;
            return true;
        };
        const bool word_start = i == 0 || !std::isalnum(static_cast<unsigned char>(s[i - 1]));
        if (!word_start) continue;
        if ((s.compare(i, 3, "335") == 0 || s.compare(i, 3, "336") == 0) && digits(i, 5))
            return true;
        if (s.compare(i, 3, "dg1") == 0 && digits(i + 2, 4) && i + 6 < s.size() && s[i + 6] == 'z')
            return true;
        if (s.compare(i, 3, "sdg") == 0) return true;
    }
    return false;
}

} // namespace

device_role classify_device(const usb_device_info& d) {
    if (d.vendor_id == vid_pmd) return device_role::camera;
    const bool usbtmc = d.find_interface(usbtmc_interface_class, usbtmc_interface_subclass);
    if (!usbtmc && !generator_vendor(d.vendor_id)) return device_role::other;
    if (d.vendor_id == vid_rigol && d.product_id == 0x0642)
        return device_role::generator; // DG1000Z
    if (generator_model(d.product) || generator_model(d.serial_number))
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
