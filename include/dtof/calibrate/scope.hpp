#pragma once

namespace dtof {

/// How a calibration varies over the sensor.
enum class calibration_scope {
    /// One curve for the whole sensor, fitted to the samples of every pixel
    /// (with per-pixel fixed-pattern phase offsets for the phase response):
    /// pooling the pixels averages the sweep noise down by their number.
    shared,
    /// One curve per pixel, as the paper calibrates: follows pixel-to-pixel
    /// differences, and needs each pixel's sweep to carry the precision alone.
    per_pixel,
};

} // namespace dtof
