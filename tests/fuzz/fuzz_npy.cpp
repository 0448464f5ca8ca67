// The .npy reader: the header parser on the bytes, and the file reader (header,
// size checks, data) on the same bytes written to a file.
#include <dtof/io/npy.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view bytes = dtof_fuzz::as_text(data, size);
    try {
        const auto h = dtof::io::parse_npy_header(bytes, "fuzz.npy");
        // What a parsed header promises.
        if (h.data_offset > bytes.size()) std::abort();
        (void)h.data_bytes();
    } catch (const dtof::io_error&) {
    }
    const auto file = dtof_fuzz::scratch() / "input.npy";
    dtof_fuzz::put(file, bytes);
    try {
        const auto a = dtof::io::read_npy_as_float(file);
        std::size_t n = 1;
        for (auto e : a.shape)
            n *= e;
        if (n != a.data.size()) std::abort();
    } catch (const dtof::io_error&) {
    }
    return 0;
}
