#pragma once
// Everything of the I/O layer: .npy files, capture, result and calibration folders, PNG
// colour maps.
// Not included here: reconstruction.hpp (writes a pipeline result; pulls in dtof/pipeline).
// Not included here: layout_comparison.hpp (a comparison of layouts; pulls in dtof/pipeline).
// Not included here: sequence_result.hpp (writes a reconstructed sequence; pulls in dtof/pipeline).
#include "animation.hpp"
#include "atomic_folder.hpp"
#include "calibration.hpp"
#include "capture.hpp"
#include "colormap.hpp"
#include "error.hpp"
#include "file.hpp"
#include "meta_json.hpp"
#include "npy.hpp"
#include "png.hpp"
#include "result.hpp"
#include "sequence.hpp"
#include "sheet.hpp"
