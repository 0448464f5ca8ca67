// The result-folder reader: the input is result.json, beside valid maps and PNGs.
#include <dtof/io/result.hpp>

#include "fuzz_support.hpp"

namespace {

const std::filesystem::path& folder() {
    static const std::filesystem::path dir = [] {
        namespace io = dtof::io;
        const auto d = dtof_fuzz::scratch() / "result";
        io::result_maps maps;
        maps.velocity_mps = dtof::image_buffer<float>(3, 2, {0.1f, -0.2f, 0.3f, 0.0f, 0.5f, -0.6f});
        maps.depth_m = dtof::image_buffer<float>(3, 2, {1.0f, 1.1f, 1.2f, 1.3f, 1.4f, 1.5f});
        maps.amplitude = dtof::image_buffer<float>(3, 2, 100.0f);
        io::write_result(d, maps, nlohmann::json::object());
        return d;
    }();
    return dir;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const auto& dir = folder();
    dtof_fuzz::put(dir / dtof::io::result_file, dtof_fuzz::as_text(data, size));
    try {
        const auto r = dtof::io::read_result(dir);
        if (!r.info.is_object() || r.maps.velocity_mps.size() != 6) std::abort();
    } catch (const dtof::io_error&) {
    }
    return 0;
}
