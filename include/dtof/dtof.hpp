#pragma once
// Every header-only module of dtof (target dtof::dtof: Eigen, xsimd and
// threads only). Convenient, and the most expensive include of the library
// (docs/architecture.md, "What an include costs"): a translation unit that
// needs one module includes that module's bundle, e.g. <dtof/estimate/estimate.hpp>.
// The I/O layer (<dtof/io/io.hpp>, target dtof::io) adds nlohmann-json and stb
// and is included on its own.
#include "align/align.hpp"
#include "calibrate/calibrate.hpp"
#include "core/core.hpp"
#include "denoise/denoise.hpp"
#include "estimate/estimate.hpp"
#include "kernels/kernels.hpp"
#include "layout/layout.hpp"
#include "model/model.hpp"
#include "pipeline/pipeline.hpp"
#include "sim/sim.hpp"
