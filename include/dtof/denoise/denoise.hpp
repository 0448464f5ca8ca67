#pragma once
// Denoising of velocity maps: robust noise estimation and a binning-based,
// amplitude- and depth-guided non-local means (docs/calibration.md).
#include "nlm.hpp"
#include "noise.hpp"
#include "velocity.hpp"
