#pragma once
// Calibration of a Doppler ToF rig (docs/calibration.md): the static
// heterodyne offset of non-orthogonal exposures and harmonics, and the phase
// response (wiggling) with its fixed-pattern part; a calibration and the two
// methods that fit one from a sweep: the rig model (rig_model.hpp) and the
// paper's (paper_method.hpp). Fitting from captures and applying a calibration
// is the pipeline's (pipeline/calibrate.hpp, reconstruct_options::calibration).
#include "calibration.hpp"
#include "error.hpp"
#include "fourier.hpp"
#include "paper_method.hpp"
#include "periodic_table.hpp"
#include "phase_response.hpp"
#include "polynomial.hpp"
#include "rig_model.hpp"
#include "scope.hpp"
#include "static_offset.hpp"
#include "sweep.hpp"
