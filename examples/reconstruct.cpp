// Reconstructs a capture folder into a result folder with the library's
// pipeline, as `dtof reconstruct` does:
//     dtof_reconstruct CAPTURE RESULT
// Link dtof::io and (for the dispatched SIMD kernels) dtof::kernels_dispatch.
#include <cstdio>
#include <exception>

#include "dtof/io/capture.hpp"
#include "dtof/io/reconstruction.hpp"
#include "dtof/pipeline/pipeline.hpp"

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: %s CAPTURE RESULT\n", argv[0]);
        return 2;
    }
    try {
        const dtof::capture cap = dtof::io::read_capture(argv[1]);
        const dtof::reconstruction r = dtof::reconstruct(cap); // default options: auto estimator
        dtof::io::write_reconstruction(argv[2], r, dtof::io::describe(r, {}));
        std::printf("%s: %zu of %zu pixels valid, estimator %s, noise %s\n", argv[2], r.valid(),
                    r.pixels(), dtof::to_string(r.used).c_str(), dtof::to_string(r.noise.source));
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "dtof_reconstruct: %s\n", e.what());
        return 1;
    }
}
