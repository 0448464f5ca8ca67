// A second translation unit using png.hpp, with the program's own copy of
// stb_image_write (extern linkage) included before it: both must coexist with
// the header's internal copy and link.
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

#include <dtof/io/png.hpp>

#include <string>
#include <vector>

bool second_tu_write_map(const std::string& path) {
    const std::vector<float> v{0.0f, 1.0f, 2.0f, 3.0f};
    dtof::io::write_colormapped_png(path, v.data(), 2, 2, dtof::io::colormap::viridis, 0.0, 3.0,
                                    "amplitude [e-]", 2);
    return true;
}

bool second_tu_own_stb(const std::string& path) {
    const unsigned char rgb[6] = {255, 0, 0, 0, 0, 255};
    return stbi_write_png(path.c_str(), 2, 1, 3, rgb, 6) != 0;
}
