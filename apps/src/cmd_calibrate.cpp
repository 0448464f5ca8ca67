// dtof calibrate: a sweep of capture folders of a static target to a
// calibration folder, through the library (dtof::calibrate): parse, read,
// call, write, print.
#include <cmath>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "commands.hpp"
#include "dtof/io/calibration.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/io/npy.hpp"
#include "dtof/pipeline/calibrate.hpp"

namespace dtof::tool {

namespace {

calibrate_options options_of(const calibrate_args& a) {
    calibrate_options o;
    if (a.method == "rig_model")
        o.method = calibration_method::rig_model;
    else if (a.method == "paper")
        o.method = calibration_method::paper;
    else
        throw usage_error("--method must be rig_model or paper, got \"" + a.method + "\"");
    if (a.harmonics < 1 || a.harmonics > 9)
        throw usage_error("--harmonics must be from 1 to 9, got " + std::to_string(a.harmonics));
    if (a.polynomial_degree < 1 || a.polynomial_degree > 9)
        throw usage_error("--polynomial-degree must be from 1 to 9, got " +
                          std::to_string(a.polynomial_degree));
    o.harmonics = a.harmonics;
    o.polynomial_degree = a.polynomial_degree;
    return o;
}

/// The target's distance along every pixel's ray [m], width x height.
image_buffer<float> target_depth(const calibrate_args& a, int width, int height) {
    if (a.target_depth_m) return image_buffer<float>(width, height, float(*a.target_depth_m));
    auto map = io::read_npy<float>(
        a.target_depth_map, {static_cast<std::size_t>(height), static_cast<std::size_t>(width)});
    return image_buffer<float>(width, height, std::move(map.data));
}

} // namespace

int run_calibrate(const calibrate_args& a, std::ostream& out, std::ostream& err) {
    (void)err;
    if (a.captures.empty())
        throw usage_error("no sweep captures: name the capture folder of every sweep step");
    if (a.target_depth_m.has_value() == !a.target_depth_map.empty())
        throw usage_error("give the target's distance either as --target-depth M or as "
                          "--target-depth-map FILE.npy (one of them)");
    if (a.target_depth_m && !(std::isfinite(*a.target_depth_m) && *a.target_depth_m > 0))
        throw usage_error("--target-depth must be a positive distance, got " +
                          std::to_string(*a.target_depth_m) + " m");
    const calibrate_options options = options_of(a);
    // Refuse an output the writer would refuse, before the work.
    io::check_writable_folder(a.out, {a.overwrite, io::calibration_file, "calibration"});

    std::vector<capture> sweep;
    sweep.reserve(a.captures.size());
    for (const auto& dir : a.captures)
        sweep.push_back(io::read_capture(dir));
    const auto depth = target_depth(a, sweep.front().meta.width, sweep.front().meta.height);

    const calibration cal = calibrate(std::span<const capture>(sweep), depth.view(), options);
    io::write_calibration(a.out, cal, a.overwrite);

    out << io::describe_calibration(cal, false);
    out << "wrote " << a.out << '\n';
    return 0;
}

} // namespace dtof::tool
