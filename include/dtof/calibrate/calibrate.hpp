#pragma once
// Calibration of a Doppler ToF rig (docs/calibration.md): the static
// heterodyne offset of non-orthogonal exposures and harmonics, and the phase
// response (wiggling) with its fixed-pattern part, and the paper's method
// fitted from a sweep (paper_method.hpp).
#include "error.hpp"
#include "fourier.hpp"
#include "paper_method.hpp"
#include "periodic_table.hpp"
#include "phase_response.hpp"
#include "polynomial.hpp"
#include "scope.hpp"
#include "static_offset.hpp"
#include "sweep.hpp"
