#pragma once
// The core: frequency plans and their orthogonality, signal models, the exact
// correlation, captures in memory, image views and buffers, errors, units.
#include "capture.hpp"
#include "constants.hpp"
#include "correlation.hpp"
#include "error.hpp"
#include "maps.hpp"
#include "orthogonality.hpp"
#include "parallel.hpp"
#include "plan.hpp"
#include "quantity.hpp"
#include "reason.hpp"
#include "sample.hpp"
#include "signal.hpp"
#include "units.hpp"
#include "view.hpp"
