// The capture-folder loader: the input is meta.json, beside a valid uint16
// raw.npy [3, 2, 4], a float32 intensity.npy and a truth_depth.npy, so that
// inputs close to a valid capture reach the data files and their checks.
#include <dtof/io/capture.hpp>

#include "fuzz_support.hpp"

namespace {

const std::filesystem::path& folder() {
    static const std::filesystem::path dir = [] {
        namespace io = dtof::io;
        const auto d = dtof_fuzz::scratch() / "capture";
        std::filesystem::create_directories(d);
        const std::vector<std::size_t> planes{3, 2, 4}, hw{2, 4};
        std::vector<std::uint16_t> dn(24);
        std::vector<float> intensity(24), depth(8, 1.5f);
        for (std::size_t i = 0; i < dn.size(); ++i) {
            dn[i] = static_cast<std::uint16_t>(100 + 37 * i);
            intensity[i] = 2.0f * static_cast<float>(dn[i]);
        }
        dtof_fuzz::put(d / "raw.npy", io::encode_npy<std::uint16_t>(planes, dn));
        dtof_fuzz::put(d / "intensity.npy", io::encode_npy<float>(planes, intensity));
        dtof_fuzz::put(d / "truth_depth.npy", io::encode_npy<float>(hw, depth));
        return d;
    }();
    return dir;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const auto& dir = folder();
    dtof_fuzz::put(dir / "meta.json", dtof_fuzz::as_text(data, size));
    const auto problems = dtof::io::validate_capture(dir);
    try {
        const auto c = dtof::io::read_capture(dir);
        // A capture that reads has no validation problem, and the planes it promises.
        if (!problems.empty()) std::abort();
        if (c.raw.pixels.size() != 24) std::abort();
        (void)dtof::io::read_capture_truth(dir);
    } catch (const dtof::io_error&) {
        // Refused; validation may have passed (the full-well check needs the data).
    }
    return 0;
}
