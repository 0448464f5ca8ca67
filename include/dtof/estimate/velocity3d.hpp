#pragma once
// The metric 3D velocity of a surface point from D-ToF's radial speed, its
// depth, and the optical flow (model.md, "3D velocity", the paper's section 7
// made exact). Pinhole camera: pixel (u, v) -> x = u - c_x, y = v - c_y,
// ray n = (x, y, F) / |(x, y, F)|, point P = Z (x, y, F) / F. The flow and the
// radial speed give three linear equations in P' = (X', Y', Z'):
//     u' = F (X' Z - X Z') / Z^2,  v' = F (Y' Z - Y Z') / Z^2,  -n . P' = v_r.
// The paper's v_x = f_x Z / F drops the X Z' term and takes v_r for Z'; both
// are exact only on the optical axis.
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

#include "../core/capture.hpp"
#include "../core/error.hpp"

namespace dtof {

struct velocity3 {
    double x = 0.0, y = 0.0, z = 0.0; ///< camera frame [m/s], z along the optical axis (away)
};

/// P' from pixel (u, v), its ToF distance along the ray [m] (the depth dtof
/// reports), the radial speed [m/s, towards the camera positive] and the
/// optical flow [pixels/s].
inline velocity3 velocity_field(const pinhole& cam, double u, double v, double distance_m,
                                double radial_mps, double flow_u, double flow_v) {
    const double F = cam.focal_px;
    if (!(F > 0)) throw domain_error("velocity_field: the focal length must be positive (pixels)");
    if (!(distance_m > 0)) throw domain_error("velocity_field: the distance must be positive");
    const double x = u - cam.cx, y = v - cam.cy;
    const double norm = std::sqrt(x * x + y * y + F * F);
    const double Z = distance_m * F / norm;
    const double X = Z * x / F, Y = Z * y / F;
    Eigen::Matrix3d A;
    A << F / Z, 0.0, -F * X / (Z * Z), //
        0.0, F / Z, -F * Y / (Z * Z),  //
        -x / norm, -y / norm, -F / norm;
    const Eigen::Vector3d b(flow_u, flow_v, radial_mps);
    const Eigen::Vector3d p = A.partialPivLu().solve(b);
    return {p[0], p[1], p[2]};
}

/// The paper's approximation: v_x = f_x Z / F, v_y = f_y Z / F, v_z = -v_r.
inline velocity3 paper_velocity_field(const pinhole& cam, double u, double v, double distance_m,
                                      double radial_mps, double flow_u, double flow_v) {
    const double F = cam.focal_px;
    const double x = u - cam.cx, y = v - cam.cy;
    const double Z = distance_m * F / std::sqrt(x * x + y * y + F * F);
    return {flow_u * Z / F, flow_v * Z / F, -radial_mps};
}

} // namespace dtof
