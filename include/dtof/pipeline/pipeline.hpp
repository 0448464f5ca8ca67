#pragma once
// The reconstruction pipeline: a capture in, maps with per-pixel sigma and
// reason out (docs/pipeline.md). Header-only; link dtof::kernels_dispatch
// (find_package(dtof COMPONENTS kernels)) for the run-time dispatched SIMD
// kernels, else the header-only kernels run.
// Not included here: closed_form.hpp, subframes.hpp (parts of reconstruct.hpp).
#include "calibrate.hpp"
#include "compare.hpp"
#include "estimator.hpp"
#include "noise.hpp"
#include "noise_limit.hpp"
#include "options.hpp"
#include "reconstruct.hpp"
#include "reconstruction.hpp"
#include "report.hpp"
#include "roles.hpp"
#include "sequence.hpp"
