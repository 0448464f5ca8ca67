#include <algorithm>
#include <cctype>
#include <string>

#include "dialect_text.hpp"
#include "dtof/drivers/dialect_registry.hpp"
#include "dtof/drivers/errors.hpp"

namespace dtof::drivers {

// Each dialect's file in this folder defines its entry.
dialect_entry keysight_dialect_entry();
dialect_entry rigol_dialect_entry();
dialect_entry siglent_dialect_entry();

const std::vector<dialect_entry>& dialect_registry() {
    // The dialects, in the order they are tried; add one entry per dialect.
    static const std::vector<dialect_entry> all{
        keysight_dialect_entry(),
        rigol_dialect_entry(),
        siglent_dialect_entry(),
    };
    return all;
}

const dialect_entry* find_dialect(std::string_view name) {
    for (const auto& e : dialect_registry())
        if (e.family.name() == name) return &e;
    return nullptr;
}

const dialect_entry& dialect_of(generator_family f) {
    if (const auto* e = find_dialect(f.name())) return *e;
    throw driver_error("no generator dialect is named '" + std::string(f.name()) +
                       "'; the dialects are " + dialect_names());
}

const dialect_entry* match_identity(const instrument_identity& id) {
    const std::string m = dialect_text::upper(id.manufacturer),
                      model = dialect_text::upper(dialect_text::trim(id.model));
    for (const auto& e : dialect_registry()) {
        const bool maker = std::any_of(e.manufacturers.begin(), e.manufacturers.end(),
                                       [&](std::string_view n) {
                                           return m.find(n) != std::string::npos;
                                       });
        if (maker && e.model_matches(model)) return &e;
    }
    return nullptr;
}

const dialect_entry* match_usb_device(std::uint16_t vendor_id, std::uint16_t product_id,
                                      std::string_view product, std::string_view serial) {
    for (const auto& e : dialect_registry())
        for (const auto& [v, p] : e.usb_ids)
            if (v == vendor_id && p == product_id) return &e;
    // A model named by a word of the product string or the serial number.
    const auto names_model = [](std::string_view text, const dialect_entry& e) {
        const std::string t = dialect_text::upper(text);
        std::size_t i = 0;
        while (i < t.size()) {
            while (i < t.size() && !std::isalnum(static_cast<unsigned char>(t[i])))
                ++i;
            std::size_t j = i;
            while (j < t.size() && std::isalnum(static_cast<unsigned char>(t[j])))
                ++j;
            if (j > i && e.model_matches(std::string_view(t).substr(i, j - i))) return true;
            i = j;
        }
        return false;
    };
    for (const auto& e : dialect_registry())
        if (names_model(product, e) || names_model(serial, e)) return &e;
    return nullptr;
}

bool generator_vendor(std::uint16_t vendor_id) {
    for (const auto& e : dialect_registry())
        if (std::find(e.usb_vendor_ids.begin(), e.usb_vendor_ids.end(), vendor_id) !=
            e.usb_vendor_ids.end())
            return true;
    return false;
}

std::string dialect_names(std::string_view separator, std::string_view last) {
    const auto& all = dialect_registry();
    std::string s;
    for (std::size_t i = 0; i < all.size(); ++i) {
        if (i > 0) s += i + 1 == all.size() ? last : separator;
        s += all[i].family.name();
    }
    return s;
}

std::string supported_generators() {
    const auto& all = dialect_registry();
    std::string s;
    for (std::size_t i = 0; i < all.size(); ++i) {
        if (i > 0) s += i + 1 == all.size() ? (all.size() > 2 ? ", and " : " and ") : ", ";
        s += all[i].description;
    }
    return s;
}

} // namespace dtof::drivers
