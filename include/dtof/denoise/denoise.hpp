#pragma once
// Denoising: robust noise estimation and a binning-based, amplitude- and
// depth-guided non-local means of velocity maps (docs/calibration.md); pooling
// of the raw measurements of similar pixels (docs/denoising.md).
#include "nlm.hpp"
#include "noise.hpp"
#include "pooled.hpp"
#include "velocity.hpp"
