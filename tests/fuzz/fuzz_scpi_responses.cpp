// Every parser of instrument text: SCPI numbers, *IDN? answers (and the
// dialect and limits they select), error-queue entries, and each dialect's
// read-back checks, all on the input as one response.
#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/scpi_dialect.hpp>

#include <cmath>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace dtof::drivers;
    const std::string_view r = dtof_fuzz::as_text(data, size);
    try {
        const auto v = parse_scpi_number(r);
        // A number that parses is finite, and its resolution is finite and bounded.
        if (!std::isfinite(v.value) || !std::isfinite(v.resolution) || !(v.resolution >= 0))
            std::abort();
        if (v.resolution > 0.5 * std::pow(10.0, max_scpi_exponent)) std::abort();
    } catch (const instrument_error&) {
    }
    try {
        const auto id = parse_idn(r);
        if (id.manufacturer.empty() || id.model.empty()) std::abort();
        for (auto f : {generator_family::keysight_trueform, generator_family::rigol_dg1000z,
                       generator_family::siglent_sdg}) {
            const auto l = limits_for(id, f);
            if (!(l.max_sine_hz > 0) || !(l.phase_resolution_deg > 0)) std::abort();
        }
        (void)dialect_for(id);
    } catch (const instrument_error&) {
    }
    const sine_setting sine{30e6, 2.0, 0.5, 1.0};
    for (auto f : {generator_family::keysight_trueform, generator_family::rigol_dg1000z,
                   generator_family::siglent_sdg}) {
        const auto d = make_dialect(f);
        for (auto parse : {&scpi_dialect::parse_frequency, &scpi_dialect::parse_phase_deg}) {
            try {
                (void)((*d).*parse)(r);
            } catch (const instrument_error&) {
            }
        }
        (void)d->parse_error(r);
        (void)d->phase_locked(r);
        instrument_setup st;
        st.reference_output = true;
        auto checks = d->setup_checks(st);
        for (auto load : {output_load::high_z, output_load::fifty_ohm})
            for (auto& c : d->channel_checks(1, sine, load))
                checks.push_back(std::move(c));
        for (const auto& c : checks) {
            try {
                (void)c.judge(r);
            } catch (const instrument_error&) {
            }
        }
    }
    try {
        (void)siglent_bswv_mismatches(r, sine);
    } catch (const instrument_error&) {
    }
    return 0;
}
