#pragma once
// Subframe alignment: dense flow on the subframes' intensity and a bilinear
// warp of every subframe's planes onto the reference subframe (the paper's
// Sec. 5, "Subframe Alignment"; docs/alignment.md). Core only: Eigen and the
// standard library.
#include "consistency.hpp"
#include "error.hpp"
#include "flow.hpp"
#include "flow_field.hpp"
#include "intensity.hpp"
#include "median.hpp"
#include "pyramid.hpp"
#include "row_loop.hpp"
#include "sample.hpp"
#include "subframe.hpp"
#include "warp.hpp"
