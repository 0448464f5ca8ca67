#pragma once
// Writing an acquired capture as a capture folder (dtof::io): the capture's
// meta.json with the sequencer's log under "acquisition". Header-only and
// not part of the compiled library: dtof::drivers does not depend on
// dtof::io, so code that includes this header links dtof::io itself.
#include <filesystem>

#include <nlohmann/json.hpp>

#include <dtof/io/capture.hpp>

#include "capture_sequencer.hpp"

namespace dtof::drivers {

/// The "acquisition" object of meta.json: how the capture was taken.
inline nlohmann::json acquisition_json(const acquisition_log& log) {
    nlohmann::json acq;
    acq["phase_origin"] = "each exposure follows its own phase sync by tau_s; start_s places it on "
                          "the common time axis in whole exposures";
    acq["tau_s"] = log.tau_s;
    acq["generators"] = log.generators;
    acq["cameras"] = log.cameras;
    acq["host_sync_s"] = log.host_sync_s;
    acq["host_start_s"] = log.host_start_s;
    return acq;
}

/// Writes the capture folder atomically (any error leaves no folder behind);
/// throws dtof::io_error for a folder it cannot write, or one that exists
/// unless `overwrite`.
inline void write_acquired(const std::filesystem::path& dir, const acquired_capture& acquired,
                           bool overwrite = false) {
    nlohmann::json extra = nlohmann::json::object();
    extra["acquisition"] = acquisition_json(acquired.log);
    dtof::io::write_capture(dir, acquired.cap, nullptr, overwrite, extra);
}

} // namespace dtof::drivers
