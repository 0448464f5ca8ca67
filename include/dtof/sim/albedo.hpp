#pragma once
// Surface reflectance: plain, or a checkerboard texture attached to the
// object (it moves with it), so that textured and untextured targets can be
// compared. Albedo is the Lambertian reflectance in [0, 1].
#include <cmath>

namespace dtof::sim {

struct albedo_pattern {
    double mean = 0.5;     ///< average reflectance
    double contrast = 0.0; ///< 0: plain; c: checker cells alternate mean (1 + c) and mean (1 - c)
    double cell_m = 0.02;  ///< checker cell size [m]

    static constexpr albedo_pattern plain(double a) { return {a, 0.0, 0.02}; }
    static constexpr albedo_pattern checker(double a, double contrast, double cell_m) {
        return {a, contrast, cell_m};
    }

    /// Reflectance at surface coordinates (u, v) [m] in the object's own frame.
    double at(double u, double v) const {
        if (contrast == 0.0 || !(cell_m > 0.0)) return mean;
        const long iu = static_cast<long>(std::floor(u / cell_m));
        const long iv = static_cast<long>(std::floor(v / cell_m));
        return (iu + iv) % 2 == 0 ? mean * (1.0 + contrast) : mean * (1.0 - contrast);
    }
};

} // namespace dtof::sim
